"""The browser viewer (``deixis serve``): a policy points live, in a web page served by viser, at a target you
drag with a gizmo.

A thin shell over ``deixis.outputs.live.LiveSession``, like MuJoCo's window: a background thread steps the session
at the control rate (30 Hz) in real time and poses the character's geoms (MuJoCo's boxes, capsules and
spheres, from ``geom_xpos``/``geom_xmat``) in the page each step. The gizmo's drag callback hands the new target
to the running episode (``LiveSession.set_target``), which turns toward it from where it is. A policy that
observes distractors (``context``) sees the env's scene around the target (redrawn with each new target), and
the page shows those objects as grey spheres.

The scene is lit by a sky-and-ground light instead of viser's default HDR environment map, whose prefiltering
held a software-WebGL page (headless Chromium) for 6-10 s before it drew the character
(``benchmarks/serve_start.py``).

viser is an optional dependency (``pip install 'deixis[serve]'``); ``require_viser`` says so in one line.
"""

from __future__ import annotations

import contextlib
import errno
import io
import socket
import threading
import time

import numpy as np

from deixis.errors import DeixisError
from deixis.evaluation.single import default_hand
from deixis.pointing import angle_label
from deixis.outputs.render import pointing_ray
from deixis.outputs.live import Goal, LiveSession

DEFAULT_PORT = 8080
DEFAULT_TARGET = (2.0, -0.9, 1.45)
HANDS = ("auto", "right", "left")
TARGET_RGB = (242, 38, 26)  # the target sphere, as in MuJoCo's window (render.TARGET_RGBA)
RAY_RGB = (255, 204, 0)
FLOOR_RGB = (205, 210, 215)
#: Sky and ground light in place of viser's default environment map, near its look (the shirt's median colour
#: 54 99 170 against 83 113 163): a hemisphere light costs nothing to set up, where the map's prefiltering
#: (PMREM) held a software-WebGL page for 6-10 s. viser's default directional lights, and their shadows, stay.
SKY_RGB, GROUND_RGB, SKY_INTENSITY = (255, 255, 255), (190, 190, 195), 2.2
DISTRACTOR_RGB = (150, 150, 160)
GHOST_OPACITY = 0.35
#: Where the ghost stands, from the character (m): beside it, on its right, so the two do not overlap.
GHOST_OFFSET = np.array([0.0, -1.1, 0.0])
#: Shown in the page and in ``--help``: how to use it.
PAGE_HELP = ("Drag the red target's gizmo (arrows: along an axis, squares: in a plane); the character turns "
             "toward it from where it is. Pick the hand and the policy on the right.")


def require_viser():
    """viser, or one line that says how to install it."""
    try:
        import viser
    except ImportError:
        raise DeixisError("deixis serve needs viser: pip install 'deixis[serve]' (or pip install viser)") from None
    return viser


def parse_port(value) -> int:
    """``value`` as a TCP port (1-65535), or one line saying what is wrong."""
    try:
        port = int(str(value).strip())
    except ValueError:
        raise DeixisError(f"--port {value}: give a port number from 1 to 65535") from None
    if not 1 <= port <= 65535:
        raise DeixisError(f"--port {port}: give a port number from 1 to 65535")
    return port


def check_port_free(host: str, port: int) -> None:
    """Refuse, in one line, a port some program already listens on (before anything heavy is loaded)."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as err:
        raise DeixisError(f"--host {host}: not an address of this machine ({err.strerror})") from None
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        # As the server will bind it (asyncio sets SO_REUSEADDR): a port held only by closed connections
        # (TIME_WAIT) is free, one with a listening socket is not.
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(address)
        except PermissionError:
            raise DeixisError(f"port {port}: not allowed to listen on it (ports below 1024 need root); "
                              "choose another with --port") from None
        except OSError as err:
            if err.errno == errno.EADDRNOTAVAIL:
                raise DeixisError(f"--host {host}: not an address of this machine ({err.strerror}); give one of its "
                                  "own (127.0.0.1, 0.0.0.0 for every interface)") from None
            raise DeixisError(f"port {port} on {host} is already in use ({err.strerror}); choose another with "
                              "--port") from None


def capsule_mesh(radius: float, half_length: float, segments: int = 20, rings: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces (outward winding) of a capsule along z: MuJoCo's capsule of ``size = (radius,
    half_length)`` in its geom frame."""
    polar = np.concatenate([np.linspace(0.0, np.pi / 2, rings + 1), np.linspace(np.pi / 2, np.pi, rings + 1)])
    offset = np.where(np.arange(len(polar)) <= rings, half_length, -half_length)
    azimuth = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    sin_p, cos_p = np.sin(polar)[:, None], np.cos(polar)[:, None]
    vertices = np.stack([radius * sin_p * np.cos(azimuth), radius * sin_p * np.sin(azimuth),
                         np.broadcast_to(radius * cos_p + offset[:, None], (len(polar), segments))], axis=-1)
    i, j = np.meshgrid(np.arange(len(polar) - 1), np.arange(segments), indexing="ij")
    a, b = i * segments + j, i * segments + (j + 1) % segments
    c, d = a + segments, b + segments
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    return vertices.reshape(-1, 3).astype(np.float32), faces.astype(np.uint32)


def geom_colour(model, geom: int) -> tuple[int, int, int]:
    """The geom's colour (its material's, else its own rgba), 0-255."""
    mat = model.geom_matid[geom]
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom]
    return tuple(int(round(255 * float(v))) for v in rgba[:3])


class Character:
    """The humanoid in a viser scene: one primitive per MuJoCo geom (floor excluded), posed from a qpos."""

    def __init__(self, scene, name: str = "/character", opacity: float | None = None):
        import mujoco

        from deixis.body import humanoid

        self._mj = mujoco
        self.model = humanoid().model
        self.data = mujoco.MjData(self.model)
        model = self.model
        self.geoms: list[int] = []
        self.handles = []
        for g in range(model.ngeom):
            kind, size = int(model.geom_type[g]), model.geom_size[g]
            label = f"{name}/{model.geom(g).name or g}"
            style = {"color": geom_colour(model, g), "opacity": opacity, "cast_shadow": opacity is None}
            if kind == mujoco.mjtGeom.mjGEOM_PLANE:
                continue
            if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                handle = scene.add_icosphere(label, radius=float(size[0]), subdivisions=2, **style)
            elif kind == mujoco.mjtGeom.mjGEOM_BOX:
                handle = scene.add_box(label, dimensions=tuple(2 * float(v) for v in size[:3]), **style)
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                vertices, faces = capsule_mesh(float(size[0]), float(size[1]))
                handle = scene.add_mesh_simple(label, vertices, faces, **style)
            else:  # the humanoid has none; a model that does shows them as spheres of their bounding radius
                handle = scene.add_icosphere(label, radius=float(model.geom_rbound[g]), subdivisions=1, **style)
            self.geoms.append(g)
            self.handles.append(handle)
        self._quat = np.zeros(4)

    def pose(self, qpos: np.ndarray) -> None:
        """Move every geom to where MuJoCo's forward kinematics puts it for ``qpos``."""
        mj, data = self._mj, self.data
        data.qpos[:] = qpos
        mj.mj_kinematics(self.model, data)
        for g, handle in zip(self.geoms, self.handles):
            mj.mju_mat2Quat(self._quat, data.geom_xmat[g])
            handle.position = data.geom_xpos[g].copy()
            handle.wxyz = self._quat.copy()

    def ray(self, hand: str, target: np.ndarray, rule: str = "forearm") -> np.ndarray:
        """``hand``'s pointing ray under ``rule`` in the pose shown, as MuJoCo's window draws it
        (``render.pointing_ray``: from the ray's tip, wrist or fingertip, as far out as the target)."""
        return pointing_ray(self.data, hand, target, rule)

    def set_visible(self, visible: bool) -> None:
        for handle in self.handles:
            handle.visible = visible


class BrowserViewer:
    """``deixis serve``: a viser server with the character, the floor, a draggable target, pickers for hand
    and policy, the live pointing angle and reward, and optionally the nearest recorded movement as a ghost.

    ``start`` binds ``host:port`` and starts the simulation thread; ``stop`` ends both. ``stats`` says how
    well the simulation kept real time.
    """

    def __init__(self, policy: str, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 target=DEFAULT_TARGET, hand: str | None = None, ghost: bool = False, policy_names=None):
        from deixis.rl.policy import bundled_policies

        self.host, self.port = host, int(port)
        self.policy_name = str(policy)
        self.policy_names = list(policy_names or bundled_policies())
        if self.policy_name not in self.policy_names:
            self.policy_names.insert(0, self.policy_name)
        self.hand_choice = hand or "auto"
        self.ghost_on = bool(ghost)
        self.session = self._new_session(self.policy_name, np.asarray(target, float))
        self.server = None
        self._lock = threading.RLock()  # the session: stepped by the thread, swapped by the policy picker
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._ghost_clip = None
        self._ghost_for: tuple | None = None
        self._ghost_time = 0.0
        self._ghost_worker: threading.Thread | None = None
        self.steps = 0
        self.late_steps = 0  # steps that began more than one control period behind the schedule
        self.step_seconds = 0.0  # time spent simulating and posing (the work of one core)
        self.started_at: float | None = None
        self.first_frame_at: float | None = None

    # ----- the session ----------------------------------------------------------------------------
    def _hand_for(self, target: np.ndarray) -> str:
        return self.hand_choice if self.hand_choice != "auto" else default_hand(target)

    def _new_session(self, name: str, target: np.ndarray) -> LiveSession:
        from deixis.rl.policy import load_policy

        goal = Goal(np.asarray(target, float), self._hand_for(np.asarray(target, float)), "your target")
        return LiveSession(load_policy(name), [goal], follow=True)

    def set_target(self, target) -> None:
        """What the gizmo's drag callback calls: point at ``target`` (world, m) with the picked hand."""
        target = np.asarray(target, float)
        self.session.set_target(target, self._hand_for(target))

    def on_drag(self, position) -> None:
        """The gizmo's drag callback (each pose change while dragging): the target follows the gizmo."""
        self.set_target(position)
        self._ghost_for = None  # look for the nearest recording again

    def set_hand(self, choice: str) -> None:
        if choice not in HANDS:
            raise DeixisError(f"hand must be one of {HANDS}, got {choice!r}")
        self.hand_choice = choice
        self.set_target(self.session.target)

    def set_policy(self, name: str) -> None:
        """Swap in a new live session with policy ``name``, from rest, toward the current target."""
        session = self._new_session(name, self.session.target)
        with self._lock:
            old, self.session, self.policy_name = self.session, session, name
        old.close()

    # ----- the page -------------------------------------------------------------------------------
    def _build_page(self) -> None:
        server = self.server
        scene = server.scene
        scene.set_up_direction("+z")
        scene.configure_environment_map(None)  # no HDR map: see SKY_RGB
        scene.add_light_hemisphere("/lights/sky", sky_color=SKY_RGB, ground_color=GROUND_RGB, intensity=SKY_INTENSITY)
        scene.add_grid("/floor/grid", width=12.0, height=12.0, cell_size=0.5, section_size=1.0,
                       plane_color=FLOOR_RGB, plane_opacity=1.0, shadow_opacity=0.3, position=(0.0, 0.0, 0.0005))
        self.character = Character(scene)
        self.ghost = Character(scene, "/ghost", opacity=GHOST_OPACITY)
        self.ghost.set_visible(False)
        target = self.session.target
        self.gizmo = scene.add_transform_controls("/target", scale=0.45, disable_rotations=True,
                                                  position=tuple(float(v) for v in target))
        scene.add_icosphere("/target/ball", radius=0.06, color=TARGET_RGB, subdivisions=3)
        from deixis.sim.config import MAX_CONTEXT_OBJECTS

        # As many as any policy may observe, hidden until a policy's scene fills them (policies can be swapped).
        self.distractors = [scene.add_icosphere(f"/distractors/{k}", radius=0.06, color=DISTRACTOR_RGB,
                                                subdivisions=2, visible=False) for k in range(MAX_CONTEXT_OBJECTS)]
        self._shown_distractors = np.zeros((0, 3))
        self.ray = scene.add_line_segments("/ray", np.zeros((1, 2, 3), np.float32), RAY_RGB, thickness=0.012)

        @self.gizmo.on_update
        def _(_event) -> None:
            self.on_drag(self.gizmo.position)

        gui = server.gui
        gui.add_markdown(PAGE_HELP)
        self.hand_picker = gui.add_dropdown("Hand", HANDS, initial_value=self.hand_choice)
        self.policy_picker = gui.add_dropdown("Policy", tuple(self.policy_names), initial_value=self.policy_name)
        self.ghost_box = gui.add_checkbox("Ghost: nearest recorded movement", initial_value=self.ghost_on)
        # Withdrawing the target: the character retracts (policies that see withdrawals; others say why not)
        self.withdraw_button = gui.add_button("Withdraw the target (retract)")
        self.readout = gui.add_markdown("starting ...")

        @self.withdraw_button.on_click
        def _(_event) -> None:
            self.session.withdraw()

        @self.hand_picker.on_update
        def _(_event) -> None:
            self.set_hand(self.hand_picker.value)
            self._ghost_for = None

        @self.policy_picker.on_update
        def _(_event) -> None:
            name = self.policy_picker.value
            if name != self.policy_name:
                self.readout.content = f"loading {name} ..."
                self.set_policy(name)

        @self.ghost_box.on_update
        def _(_event) -> None:
            self.ghost_on = bool(self.ghost_box.value)
            if not self.ghost_on:
                self.ghost.set_visible(False)

        # From the front-left, a three-quarter view of the character and the space in front of it, where the
        # targets are; the look-at point sits right of the middle, so the GUI panel (right) covers neither.
        look_at = np.array([0.7, -0.5, 0.95])
        server.initial_camera.look_at = tuple(look_at)
        server.initial_camera.position = tuple(look_at + np.array([2.6, 1.9, 0.55]))

    def readout_text(self) -> str:
        s = self.session
        state = "fell, restarting" if s.fell else s.state
        x, y, z = s.target
        return (f"**{s.policy.name}**, {s.goal.hand} hand, {state}  \n"
                f"target ({x:.2f}, {y:.2f}, {z:.2f}) m  \n"
                f"{angle_label(s.rule)} **{np.degrees(s.angle):.1f}°**  \n"
                f"pointing reward **{s.reward:.3f}** (best {s.best_reward:.3f})" + (f"  \n{s.note}" if s.note else ""))

    # ----- the ghost ------------------------------------------------------------------------------
    def _update_ghost(self) -> None:
        """Play the nearest recorded movement (same hand, nearest target), see-through beside the character (``GHOST_OFFSET``), in a loop; it
        is looked up in a worker thread (the dataset may open slowly the first time)."""
        key = (tuple(np.round(self.session.target, 2)), self.session.hand)
        if self._ghost_for != key and (self._ghost_worker is None or not self._ghost_worker.is_alive()):
            self._ghost_for = key

            def find(target=np.array(key[0]), hand=key[1]) -> None:
                from deixis.evaluation.single import nearest_recorded_movement

                try:
                    self._ghost_clip, self._ghost_time = nearest_recorded_movement(target, hand), 0.0
                except DeixisError:
                    self._ghost_clip = None

            self._ghost_worker = threading.Thread(target=find, name="deixis-serve-ghost", daemon=True)
            self._ghost_worker.start()
        clip = self._ghost_clip
        if clip is None:
            self.ghost.set_visible(False)
            return
        from deixis.body import humanoid

        self._ghost_time = (self._ghost_time + self.session.dt) % max(clip.duration, self.session.dt)
        root_pos, root_quat, joints = clip.sample(np.array([self._ghost_time]))
        self.ghost.pose(humanoid().qpos(root_pos[0] + GHOST_OFFSET, root_quat[0], joints[0]))
        self.ghost.set_visible(True)

    # ----- the loop -------------------------------------------------------------------------------
    def _frame(self) -> None:
        with self._lock:
            session = self.session
            qpos = session.step()
        with self.server.atomic():
            self.character.pose(qpos)
            ray = self.character.ray(session.hand, session.target, session.rule)
            self.ray.points = ray[None].astype(np.float32)
            self._show_distractors(session)
            if self.ghost_on:
                self._update_ghost()
            if self.steps % 6 == 0:  # 5 Hz is plenty for text
                self.readout.content = self.readout_text()
        self.server.flush()

    def distractor_positions(self, session: LiveSession | None = None) -> np.ndarray:
        """The objects beside the target that the session's policy observes (k, 3), world m; (0, 3) if none."""
        env = (session or self.session).env
        if not env.n_context:
            return np.zeros((0, 3))
        return env.context[0][env.context_mask[0]]

    def _show_distractors(self, session: LiveSession) -> None:
        """Move the spheres to the session's scene; only when it changed (a new target or policy), not per frame."""
        objects = self.distractor_positions(session)
        if np.array_equal(objects, self._shown_distractors):
            return
        self._shown_distractors = objects.copy()
        for k, sphere in enumerate(self.distractors):
            if k < len(objects):
                sphere.position = tuple(float(v) for v in objects[k])
            if sphere.visible != (k < len(objects)):
                sphere.visible = k < len(objects)

    def _run(self) -> None:
        period = self.session.dt
        next_time = time.perf_counter()
        while not self._stop.is_set():
            began = time.perf_counter()
            if began - next_time > period:
                self.late_steps += 1
                next_time = began  # behind: do not try to catch up in a burst
            self._frame()
            self.steps += 1
            self.step_seconds += time.perf_counter() - began
            if self.first_frame_at is None:
                self.first_frame_at = time.perf_counter()
            next_time += period
            self._stop.wait(max(0.0, next_time - time.perf_counter()))

    def start(self) -> str:
        """Bind the server and start the simulation; returns the page's URL."""
        viser = require_viser()
        self.started_at = time.perf_counter()
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: deixis serve prints the URL itself
                self.server = viser.ViserServer(host=self.host, port=self.port, label="deixis", verbose=False)
        except OSError as err:
            raise DeixisError(f"could not serve on {self.host}:{self.port}: {err.strerror or err}") from None
        if self.server.get_port() != self.port:  # viser moves to a free port; someone took ours meanwhile
            self._stop_server()
            raise DeixisError(f"port {self.port} on {self.host} is already in use; choose another with --port")
        # Nothing leaves this machine: no share button, and no share tunnel (to viser's public relay) on request.
        self.server.request_share_url = lambda *args, **kwargs: None
        self.server.gui.configure_theme(show_share_button=False, control_width="medium")
        self._build_page()
        self.character.pose(self.session.qpos)
        self._thread = threading.Thread(target=self._run, name="deixis-serve-sim", daemon=True)
        self._thread.start()
        return self.url

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    def stats(self) -> dict:
        """Control steps run, wall seconds, steps per second and the real-time factor (simulated / wall time),
        the share of one core the simulation used, and steps that started late."""
        wall = 0.0 if self.started_at is None or self.first_frame_at is None else time.perf_counter() - self.first_frame_at
        dt = self.session.dt
        return {"steps": self.steps, "seconds": wall, "steps_per_s": self.steps / wall if wall > 0 else 0.0,
                "realtime_factor": self.steps * dt / wall if wall > 0 else 0.0,
                "core_share": self.step_seconds / wall if wall > 0 else 0.0, "late_steps": self.late_steps}

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)
        self._stop_server()
        self.session.close()

    def _stop_server(self) -> None:
        if self.server is not None:
            with contextlib.redirect_stdout(io.StringIO()):  # "(viser) Server stopped"
                self.server.stop()
            self.server = None
