"""The interactive viewer: a policy points live in MuJoCo's window at targets picked from the keyboard, or a
recorded clip plays in a loop.

The window only draws. ``LiveSession`` (a policy in the simulator) and ``ClipPlayback`` (a recording) make the
poses, one control step at a time, so both run, and are tested, without a display. ``Pacer`` keeps the motion
on the wall clock: each drawn frame advances as many control steps as have come due, so a window that draws
slowly (software OpenGL draws a few frames a second) drops frames rather than slowing the motion, and says so
when even that cannot keep up.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np

from deixis.errors import DeixisError
from deixis.motion.clip import MotionClip
from deixis.pointing import angle_label

KEY_HELP = "Up/Down: next/previous target   Enter: random target   Left/Right: that hand   Space: pause   Backspace: restart"
#: The keys as the window shows them, bottom left: (keys, what they do), one per line.
KEY_TABLE = (("Up / Down", "next / previous target"), ("Enter", "random target"), ("Left / Right", "that hand"),
             ("Space", "pause"), ("Backspace", "restart"), ("Tab / Shift+Tab", "MuJoCo's panels"))
#: ``--clip`` mode's keys: a recording has no targets or hands to pick.
CLIP_KEY_HELP = "Space: pause   Backspace: from the start"
CLIP_KEY_TABLE = (("Space", "pause"), ("Backspace", "from the start"), ("Tab / Shift+Tab", "MuJoCo's panels"))
#: Below this real-time factor the status line says that the motion runs slower than real time.
REALTIME_ENOUGH = 0.95
# GLFW key codes, as MuJoCo's viewer passes them to key_callback. Letters are avoided: MuJoCo's viewer already
# binds most of them to its rendering flags.
KEY_SPACE, KEY_ENTER, KEY_BACKSPACE, KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 32, 257, 259, 262, 263, 264, 265
KEY_DELETE = 261
#: The key that withdraws the target, listed only for a policy that sees withdrawals (it then retracts).
WITHDRAW_KEY = ("Delete", "withdraw the target (retract)")
#: Random targets (Enter) are drawn from this box in the character's frame (m): in front, at pointing heights.
RANDOM_TARGET_BOX = ((1.0, 2.5), (-1.5, 1.5), (0.5, 2.0))


@dataclass
class Goal:
    """A target to point at, the hand to point with, and a label for the status line."""

    target: np.ndarray
    hand: str
    label: str


class LiveSession:
    """One humanoid driven by ``policy`` from the rest pose toward the current goal. An episode lasts
    ``episode_s``; it then holds ``hold_s`` and starts again. Keys (``handle_key``) change goal, hand or pause;
    ``set_target`` (any thread) gives a new goal. For a policy that sees the target's withdrawal
    (``sim.observation.observe_withdrawal``), ``withdraw`` (any thread; the Delete key) withdraws the target of the running
    episode: the character retracts to rest; a new target (or a restart) makes one stand again.

    With ``follow=True`` (the browser viewer) a new target changes the goal of the running episode in place, so
    the character turns from where it is toward it, and the episode does not end (unless the character falls:
    it then holds and starts again from rest). A policy that observes its episode phase (DeepMimic) still
    runs episodes of ``episode_s``, each new one from rest."""

    key_help, key_table = KEY_HELP, KEY_TABLE

    def __init__(self, policy, goals: list[Goal], episode_s: float = 3.0, hold_s: float = 1.0, seed: int = 0,
                 follow: bool = False):
        from deixis.evaluation.protocol import policy_env, policy_rule

        if not goals:
            raise DeixisError("the viewer needs at least one target")
        self.policy = policy
        self.rule = policy_rule(policy)  # of the reward, the angle and the drawn ray
        self.goals = list(goals)
        self.goal_index = 0
        self.goal = self.goals[0]
        self.env = policy_env(policy, 1)
        self.follow = bool(follow)
        if self.follow and not self.env.with_phase:
            episode_s = float("inf")
        self.episode_s, self.hold_steps = float(episode_s), int(round(hold_s * 30))
        self.rng = np.random.default_rng(seed)
        self.dt = self.env.control_dt
        self.paused = False
        self.steps = 0  # control steps simulated since construction
        self._pending: list[int] = []  # keys arrive on the window's thread; they are applied in step()
        self._new_goal: Goal | None = None  # the latest set_target (drags send many; only the last counts)
        self._goal_lock = threading.Lock()
        from deixis.evaluation.protocol import observes_withdrawal

        self.can_withdraw = observes_withdrawal(policy)
        if self.can_withdraw:
            self.key_table = KEY_TABLE[:-1] + (WITHDRAW_KEY,) + KEY_TABLE[-1:]
            self.key_help = KEY_HELP + "   Delete: withdraw the target"
        self.note = ""  # a one-off remark for the status line (why a key did nothing)
        self._withdraw_now = False
        self.restart()

    def restart(self) -> None:
        from deixis.evaluation.protocol import reset_at_rest

        self.obs, _ = reset_at_rest(self.env, self.goal.target[None], [self.goal.hand], np.array([self.episode_s]))
        start = self.env.evaluate_rewards()
        self.reward, self.angle = float(start["reward_pointing"][0]), float(start["pointing_angle"][0])
        self.best_reward = self.reward
        self.ended_for = -1  # control steps since the episode ended; -1 while it runs
        self.fell = False
        self.withdrawn = False
        self.note = ""

    def handle_key(self, key: int) -> None:
        self._pending.append(int(key))

    def set_target(self, target, hand: str | None = None, label: str = "your target") -> None:
        """Point at world position ``target`` (m) with ``hand`` (None: the hand on the target's side) from the
        next step on. Safe from any thread (a viewer's callbacks): the goal is applied in ``step``."""
        target = np.array(target, dtype=float).reshape(3)
        if not np.isfinite(target).all():
            raise DeixisError(f"target {target.tolist()}: give finite coordinates")
        if hand is None:
            hand = "left" if target[1] > 0.05 else "right"
        if hand not in ("right", "left"):
            raise DeixisError(f"hand must be right or left, got {hand!r}")
        with self._goal_lock:
            self._new_goal = Goal(target, hand, label)

    def withdraw(self) -> None:
        """Withdraw the current target from the next step on (any thread): a policy that sees withdrawals
        retracts; for any other the status line says why nothing happens."""
        self._withdraw_now = True

    def _retarget(self, goal: Goal) -> None:
        self.goal = goal
        if self.follow and self.ended_for < 0:  # the running episode turns toward the new goal
            self.obs = self.env.set_goal(goal.target, goal.hand)
            self.withdrawn = False
            start = self.env.evaluate_rewards()
            self.reward, self.angle = float(start["reward_pointing"][0]), float(start["pointing_angle"][0])
            self.best_reward = self.reward
        else:
            self.restart()

    def _apply(self, key: int) -> None:
        if key == KEY_SPACE:
            self.paused = not self.paused
            return
        if key in (KEY_UP, KEY_DOWN):
            self.goal_index = (self.goal_index + (1 if key == KEY_UP else -1)) % len(self.goals)
            self.goal = self.goals[self.goal_index]
        elif key == KEY_ENTER:
            low, high = np.array(RANDOM_TARGET_BOX).T
            target = self.rng.uniform(low, high)
            self.goal = Goal(target, "left" if target[1] > 0 else "right", "random target")
        elif key in (KEY_LEFT, KEY_RIGHT):
            self.goal = Goal(self.goal.target, "left" if key == KEY_LEFT else "right", self.goal.label)
        elif key == KEY_DELETE:
            self.withdraw()
            return
        elif key != KEY_BACKSPACE:
            return
        self.restart()

    def step(self) -> np.ndarray:
        """Apply pending keys, advance one control step (unless paused) and return the pose (qpos)."""
        while self._pending:
            self._apply(self._pending.pop(0))
        with self._goal_lock:
            goal, self._new_goal = self._new_goal, None
        if goal is not None:
            self._retarget(goal)
        if self._withdraw_now:
            self._withdraw_now = False
            if not self.can_withdraw:
                self.note = f"{self.policy.name} cannot retract: it was not trained to see a withdrawal"
            elif self.ended_for < 0 and not self.withdrawn:
                self.obs = self.env.withdraw()
                self.withdrawn = True
        if self.paused:
            return self.qpos
        if self.ended_for >= 0:
            self.ended_for += 1
            if self.ended_for > self.hold_steps:
                self.restart()
            return self.qpos
        self.obs, _, terminated, truncated, info = self.env.step(self.policy.act(self.obs, deterministic=True))
        self.steps += 1
        self.reward, self.angle = float(info["reward_pointing"][0]), float(info["pointing_angle"][0])
        self.best_reward = max(self.best_reward, self.reward)
        if terminated[0] or truncated[0]:
            self.fell = bool(terminated[0])
            self.ended_for = 0
        return self.qpos

    @property
    def qpos(self) -> np.ndarray:
        return np.array(self.env.physics.qpos[0])

    @property
    def target(self) -> np.ndarray:
        return self.goal.target

    @property
    def hand(self) -> str:
        return self.goal.hand

    @property
    def view_target(self) -> np.ndarray:
        """What the camera frames with the character."""
        return self.goal.target

    def status(self) -> str:
        x, y, z = self.goal.target
        state = self.state
        note = f"\n{self.note}" if self.note else ""
        return (f"{self.policy.name}: {self.goal.label}, {self.goal.hand} hand, target ({x:.2f}, {y:.2f}, {z:.2f}) m\n"
                f"{state}: reward {self.reward:.3f} (best {self.best_reward:.3f}), "
                f"{angle_label(self.rule)} {np.degrees(self.angle):.1f} deg{note}")

    @property
    def state(self) -> str:
        """paused, fell, holding (the episode's end), retracting (its target withdrawn) or pointing."""
        if self.paused:
            return "paused"
        if self.fell:
            return "fell"
        if self.ended_for >= 0:
            return "holding"
        return "retracting" if self.withdrawn else "pointing"

    def close(self) -> None:
        self.env.close()


class ClipPlayback:
    """A recorded clip played in a loop at the control rate; the target of the movement under way is shown, with
    the pointing ray of the clip's rule: the one ``deixis generate`` recorded (the policy's own,
    ``meta["pointing_rule"]``), else the paper's forearm rule (a recording has no policy of its own). Its
    status line says where the movement is (its phases, from the clip's annotation) and the pointing angle."""

    key_help, key_table = CLIP_KEY_HELP, CLIP_KEY_TABLE

    def __init__(self, clip: MotionClip, name: str = "clip", rate_hz: float = 30.0):
        from deixis.body import humanoid
        from deixis.pointing import RULES

        if clip.n_frames < 2:
            raise DeixisError(f"{name}: a clip needs at least 2 frames to play, it has {clip.n_frames}")
        self.clip, self.name, self.dt = clip, name, 1.0 / rate_hz
        rule = clip.meta.get("pointing_rule")
        self.rule = rule if rule in RULES else "forearm"
        self.humanoid = humanoid()
        self.time = 0.0
        self.paused = False
        self._pending: list[int] = []

    def handle_key(self, key: int) -> None:
        self._pending.append(int(key))

    def step(self) -> np.ndarray:
        while self._pending:
            key = self._pending.pop(0)
            if key == KEY_SPACE:
                self.paused = not self.paused
            elif key == KEY_BACKSPACE:
                self.time = 0.0
        if not self.paused:
            self.time += self.dt
            if self.time > self.clip.duration:
                self.time = 0.0
        return self.qpos

    @property
    def qpos(self) -> np.ndarray:
        root_pos, root_quat, joints = self.clip.sample(np.array([self.time]))
        return self.humanoid.qpos(root_pos[0], root_quat[0], joints[0])

    def _movement(self):
        for movement in self.clip.movements:
            if movement.start <= self.time <= movement.end:
                return movement
        return None

    @property
    def target(self) -> np.ndarray | None:
        movement = self._movement()
        if movement is None or movement.target_id is None:
            return None
        target = self.clip.target(movement.target_id)
        return None if target is None else target.position

    @property
    def hand(self) -> str | None:
        movement = self._movement()
        return None if movement is None else movement.hand

    @property
    def view_target(self) -> np.ndarray | None:
        """What the camera frames with the character: the target under way, else the clip's first."""
        target = self.target
        if target is None and self.clip.targets:
            target = self.clip.targets[0].position
        return target

    def phase(self) -> str:
        """Where the clip is: "rest", or the phase of the movement under way, by its annotation."""
        m = self._movement()
        if m is None:
            return "rest" if self.clip.movements else "no movement annotated (this format keeps poses only)"
        if self.time < m.rise_end:
            return f"{m.hand} hand rising (apex at {m.rise_end:.2f} s)"
        if self.time < m.hold_end:
            return f"{m.hand} hand holding (apex at {m.rise_end:.2f} s)"
        return f"{m.hand} hand returning"

    def status(self) -> str:
        from deixis.pointing import pose_pointing_angle

        lines = [f"{self.name}: t = {self.time:.2f} / {self.clip.duration:.2f} s, {self.phase()}"]
        target, hand = self.target, self.hand
        if target is not None and hand is not None:
            pose = self.humanoid.fk(*self.clip.sample(np.array([self.time])))
            angle = float(pose_pointing_angle(pose, hand, target, self.rule)[0])
            x, y, z = target
            lines.append(f"target ({x:.2f}, {y:.2f}, {z:.2f}) m, {angle_label(self.rule)} {np.degrees(angle):.1f} deg")
        return "\n".join(lines)

    def close(self) -> None:
        pass


class Pacer:
    """Control steps per drawn frame, so that the motion keeps to the wall clock (``clock``, seconds).

    ``advance()`` (once a frame) says how many control steps of ``dt`` have come due since the last frame; the
    first frame is the start (0 steps). One frame advances at most ``max_catch_up_s`` of motion: past that,
    the time this machine could not simulate is let go (the motion then runs slower than real time, and
    ``real_time_factor`` says so) rather than made up in a burst. ``wait()`` sleeps until the next step is due.
    """

    def __init__(self, dt: float, max_catch_up_s: float = 1.0, clock=time.perf_counter, window_s: float = 2.0):
        self.dt, self.clock, self.window_s = float(dt), clock, float(window_s)
        self.max_steps = max(1, int(round(max_catch_up_s / dt)))
        self.started: float | None = None
        self.steps = 0  # control steps advanced
        self.frames = 0  # frames drawn (advance calls)
        self._lost_s = 0.0  # wall time let go while behind
        self._recent: list[tuple[float, int]] = []  # (time, steps) of the latest frames, for the status line

    def advance(self, steps: int | None = None) -> int:
        """The control steps this frame advances (``steps``, if given, instead of the clock's: a window that is
        not kept to real time)."""
        now = self.clock()
        if self.started is None:
            self.started = now
            n = 0
        elif steps is not None:
            n = steps
        else:
            n = int(np.floor((now - self.started - self._lost_s) / self.dt + 1e-9)) - self.steps
            if n > self.max_steps:
                self._lost_s += (n - self.max_steps) * self.dt
                n = self.max_steps
            n = max(n, 0)
        self.steps += n
        self.frames += 1
        self._recent.append((now, self.steps))
        while len(self._recent) > 2 and now - self._recent[1][0] >= self.window_s:
            self._recent.pop(0)
        return n

    def wait(self) -> None:
        if self.started is not None:
            time.sleep(max(0.0, self.started + self._lost_s + (self.steps + 1) * self.dt - self.clock()))

    def rates(self, recent: bool = False) -> tuple[float, float]:
        """(frames drawn per second, real-time factor: motion seconds per wall second), over the latest
        ``window_s`` or since the start."""
        if not self._recent:  # no frame drawn
            return 0.0, 1.0
        (t0, s0), (t1, s1) = (self._recent[0], self._recent[-1]) if recent else ((self.started, 0), self._recent[-1])
        frames = len(self._recent) - 1 if recent else self.frames - 1
        wall = t1 - t0
        if wall <= 0:
            return 0.0, 1.0
        return frames / wall, (s1 - s0) * self.dt / wall

    def status(self) -> str:
        """The status line's clock: frames per second, and the real-time factor when the motion lags."""
        fps, factor = self.rates(recent=True)
        if factor >= REALTIME_ENOUGH:
            return f"{fps:.1f} frames/s, motion in real time"
        return f"{fps:.1f} frames/s, motion at {factor:.2f}x real time: this machine cannot keep up"


def check_display() -> None:
    """MuJoCo's window needs a display; say how to get pictures without one."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise DeixisError("deixis view opens a window and this machine has no display (DISPLAY is unset); "
                          "use `deixis render` for a video, or run the viewer on a desktop")


def view_camera(chest: np.ndarray, target: np.ndarray | None, fovy: float = 45.0,
                aspect: float = 1.3) -> tuple[np.ndarray, float, float, float]:
    """Lookat, distance, azimuth and elevation (MuJoCo's free camera, degrees) that show the whole character
    (chest at ``chest``, feet on the floor) and ``target``: the camera looks at the middle of the two, from the
    side of the character's front, across the line between them (a three-quarter view), and backs off until
    both fit in a window of ``aspect`` (width / height) with MuJoCo's vertical field of view ``fovy``."""
    chest = np.asarray(chest, float)
    target = chest + np.array([1.0, 0.0, 0.0]) if target is None else np.asarray(target, float)
    spread = target[:2] - chest[:2]
    across = np.array([-spread[1], spread[0]])  # perpendicular to the chest-target line, on the floor
    if np.linalg.norm(across) < 1e-6:  # target straight above the chest
        across = np.array([0.0, 1.0])
    across /= np.linalg.norm(across)
    if across[0] < 0:  # look from the character's front side
        across = -across
    side = across + np.array([1.0, 0.0])  # halfway to a view from straight ahead
    side /= np.linalg.norm(side)
    top = max(chest[2] + 0.55, target[2]) + 0.25  # head and the target, with a margin
    bottom = min(0.0, target[2]) - 0.1  # feet and the target
    lookat = np.array([*(0.5 * (chest[:2] + target[:2])), 0.5 * (top + bottom)])
    width = abs(float(np.dot(spread, [-side[1], side[0]]))) + 1.2  # the spread across the view, plus arms
    tan_half = np.tan(np.radians(fovy) / 2)
    distance = max(3.0, 1.25 * (top - bottom) / 2 / tan_half, 1.25 * width / 2 / (tan_half * aspect))
    azimuth = float(np.degrees(np.arctan2(-side[1], -side[0])))  # the camera looks along -side
    return lookat, float(distance), azimuth, -12.0


def _aim(cam, model, data, target: np.ndarray | None) -> None:
    lookat, distance, azimuth, elevation = view_camera(data.xpos[model.body("chest").id], target,
                                                       fovy=float(model.vis.global_.fovy))
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation


def launch_framed(model, data, target: np.ndarray | None, **kwargs):
    """MuJoCo's passive viewer on ``model`` and ``data``, its camera aimed (``view_camera``) before the window
    draws its first frame. The viewer makes its camera itself (``mujoco.MjvCamera()``, looking at the origin from
    2 m: a close-up of the legs) and starts drawing before ``launch_passive`` returns; a software GL then shows
    that frame for a second. So the camera it makes is, for the launch only, one already aimed."""
    import mujoco
    import mujoco.viewer

    cam = mujoco.MjvCamera()
    _aim(cam, model, data, target)
    make = mujoco.MjvCamera
    mujoco.MjvCamera = lambda: cam
    try:
        handle = mujoco.viewer.launch_passive(model, data, **kwargs)
    finally:
        mujoco.MjvCamera = make
    with handle.lock():  # a viewer that made its camera otherwise is aimed now
        _aim(handle.cam, model, data, target)
    return handle


def _progress(session, model, data) -> dict:
    """Where the session stands: its reward (live sessions) and the fingertip's distance to the target."""
    out: dict = {"status": session.status()}
    if hasattr(session, "reward"):
        out["reward"], out["best_reward"] = session.reward, session.best_reward
    if session.target is not None and session.hand is not None:
        tip = data.site_xpos[model.site(f"{session.hand}_fingertip").id]
        out["fingertip_to_target_m"] = float(np.linalg.norm(np.asarray(session.target, float) - tip))
    return out


def run_window(session: LiveSession | ClipPlayback, realtime: bool = True, seconds: float | None = None) -> dict:
    """Show ``session`` in MuJoCo's passive viewer until the window is closed (or after ``seconds``).

    ``realtime``: the motion keeps to the wall clock (``Pacer``: each frame advances the control steps that came
    due); otherwise every frame advances one step, as fast as the window draws. Returns a summary: frames shown,
    seconds, motion seconds, frames per second and the real-time factor, where the session stood on the first
    and the last frame (status line, reward, fingertip-target distance), and the camera it started with.
    """
    import mujoco

    from deixis.body import humanoid
    from deixis.render import add_pointing_ray, add_sphere

    check_display()
    model = humanoid().model
    data = mujoco.MjData(model)
    data.qpos[:] = session.qpos
    mujoco.mj_forward(model, data)
    before = set(threading.enumerate())
    try:
        # MuJoCo's side panels (Tab / Shift+Tab bring them back) would cover the character and the target.
        handle = launch_framed(model, data, None if session.view_target is None else np.array(session.view_target),
                               key_callback=session.handle_key, show_left_ui=False, show_right_ui=False)
    except Exception as err:  # no GLFW window (or, on macOS, not started with mjpython)
        hint = " (on macOS, start it with mjpython)" if sys.platform == "darwin" else ""
        raise DeixisError(f"could not open MuJoCo's viewer window{hint}: {err}") from err
    window_threads = [t for t in threading.enumerate() if t not in before]
    keys = ("\n".join(k for k, _ in session.key_table), "\n".join(v for _, v in session.key_table))
    summary: dict = {"frames": 0, "keys": [k for k, _ in session.key_table]}
    pacer = Pacer(session.dt)
    with handle:
        aimed_at = None
        qpos = session.qpos
        started = time.perf_counter()
        while handle.is_running() and (seconds is None or time.perf_counter() - started < seconds):
            for _ in range(pacer.advance(None if realtime else 1)):
                qpos = session.step()
            # The handle's lock is MuJoCo's (not reentrant) mutex: hold it only while changing what the window
            # draws. set_texts and sync take it themselves, so they are called outside it.
            with handle.lock():
                data.qpos[:] = qpos
                data.qvel[:] = 0.0
                mujoco.mj_forward(model, data)
                target = None if session.target is None else np.array(session.target, float)
                framed = None if session.view_target is None else np.array(session.view_target, float)
                if summary["frames"] == 0 or (framed is not None and (aimed_at is None
                                                                       or not np.allclose(framed, aimed_at))):
                    _aim(handle.cam, model, data, framed)  # first frame, and each new target: both in view
                    aimed_at = framed
                scene = handle.user_scn
                scene.ngeom = 0
                if target is not None:
                    add_sphere(scene, target)
                    if session.hand is not None:
                        add_pointing_ray(scene, data, session.hand, target, session.rule)
                progress = _progress(session, model, data)
            if realtime and summary["frames"] > 0:
                progress["status"] += "\n" + pacer.status()
            if summary["frames"] == 0:
                summary["first"] = progress
                summary["camera"] = {"lookat": [float(v) for v in handle.cam.lookat],
                                     "distance": float(handle.cam.distance),
                                     "azimuth": float(handle.cam.azimuth), "elevation": float(handle.cam.elevation)}
            summary["last"] = progress
            summary["frames"] += 1
            handle.set_texts([(None, mujoco.mjtGridPos.mjGRID_TOPLEFT, progress["status"], None),
                              (None, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, *keys)])
            handle.sync()
            if summary["frames"] == 1:
                print(session.key_help, flush=True)  # the window is up, showing its first frame
            if realtime:
                pacer.wait()
        summary["seconds"] = wall = time.perf_counter() - started
        motion = pacer.steps * session.dt
        recent_fps, recent_factor = pacer.rates(recent=True)
        summary.update({"motion_seconds": motion, "frames_per_second": round(summary["frames"] / wall, 3),
                        "real_time_factor": round(motion / wall, 4) if realtime else None,
                        # what the status line said last: over the latest window_s
                        "recent": {"window_s": pacer.window_s, "frames_per_second": round(recent_fps, 3),
                                   "real_time_factor": round(recent_factor, 4) if realtime else None}})
    # Closing only asks the window's thread to stop; let it tear GLFW down before Python exits (or crashes
    # at exit: MuJoCo's render loop still running while the interpreter shuts down).
    for thread in window_threads:
        thread.join(timeout=10.0)
    return summary
