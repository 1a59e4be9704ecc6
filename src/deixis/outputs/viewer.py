"""The interactive viewer: MuJoCo's window draws a ``LiveSession`` (a policy pointing live at targets picked
from the keyboard) or a ``ClipPlayback`` (a recorded clip in a loop), both from ``outputs.live``.

The window only draws; the sessions make the poses, so they run, and are tested, without a display.
``Pacer`` keeps the motion on the wall clock: each drawn frame advances as many control steps as have come
due, so a window that draws slowly (software OpenGL draws a few frames a second) drops frames rather than
slowing the motion, and says so when even that cannot keep up.
"""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np

from deixis.errors import DeixisError
from deixis.outputs.live import ClipPlayback, LiveSession

#: Below this real-time factor the status line says that the motion runs slower than real time.
REALTIME_ENOUGH = 0.95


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


#: The viewer model's target body: a mocap sphere, so that the target is in the window's first drawn frame (the
#: scene's user geoms, where the pointing ray is drawn, reach the window only at its first sync).
VIEW_TARGET = "view_target"


def viewer_model():
    """The humanoid with the target as a mocap body (``VIEW_TARGET``: a red sphere that collides with nothing).
    The humanoid's bodies, joints and sites keep their ids."""
    import mujoco

    from deixis.body import asset_xml
    from deixis.outputs.render import TARGET_RGBA

    spec = mujoco.MjSpec.from_string(asset_xml())
    body = spec.worldbody.add_body(name=VIEW_TARGET, mocap=True, pos=[0.5, 0.0, 1.0])  # inside the scene's extent
    body.add_geom(name=VIEW_TARGET, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.06, 0.0, 0.0],
                  rgba=TARGET_RGBA, contype=0, conaffinity=0)
    return spec.compile()


#: Where the target sphere waits while there is no target: beyond the far clip plane (200 m), reflection and all.
NO_TARGET = np.array([0.0, 0.0, -1e4])


def show_target(model, data, target: np.ndarray | None) -> None:
    """Put the viewer model's target sphere at ``target``, or out of sight (None). It is moved rather than made
    transparent, since the window takes the data it draws at each sync but not (in every MuJoCo) the model."""
    data.mocap_pos[model.body(VIEW_TARGET).mocapid[0]] = NO_TARGET if target is None else target


def framing_model(model, data, target: np.ndarray | None):
    """A copy of ``model`` whose default free camera is ``view_camera``'s framing of the character and
    ``target``: MuJoCo sets that camera (``mjv_defaultFreeCamera``: lookat = ``stat.center``, distance = 1.5 x
    ``stat.extent``, ``vis.global`` azimuth and elevation) when its viewer loads a model, and Ctrl+A brings it
    back. ``stat.extent`` also scales the clip planes, shadows and fog, so their factors are divided by the same
    ratio: the rendered depths stay the model's."""
    import copy

    framed = copy.copy(model)
    lookat, distance, azimuth, elevation = view_camera(data.xpos[model.body("chest").id], target,
                                                       fovy=float(model.vis.global_.fovy))
    ratio = (distance / 1.5) / float(model.stat.extent)
    framed.stat.center[:] = lookat
    framed.stat.extent = distance / 1.5
    framed.vis.global_.azimuth, framed.vis.global_.elevation = azimuth, elevation
    for name in ("znear", "zfar", "shadowclip", "fogstart", "fogend"):
        setattr(framed.vis.map, name, getattr(model.vis.map, name) / ratio)
    return framed


def launch_framed(model, data, target: np.ndarray | None, **kwargs):
    """MuJoCo's passive viewer on ``data``, aimed at the character and ``target`` (``view_camera``) from its
    first drawn frame on.

    The viewer resets its camera to MuJoCo's default (the origin from 2 m: a close-up of the legs) when its render
    loop starts, and draws the model's first frame in the same pass that loads it, before ``launch_passive``
    returns; aiming the camera afterwards leaves that first frame wrong (a software GL shows it for a second). A
    viewer that loads a model under a name aligns its camera to the model's default free camera in that pass, so
    the viewer is given ``framing_model``'s copy of the model under a name. (That takes MuJoCo's internal
    ``_reload``; a MuJoCo without it still launches, aimed from its second frame on.)"""
    import mujoco
    import mujoco.viewer

    reload = getattr(mujoco.viewer, "_reload", None)

    def reload_named(simulate, loader, notify_loaded=None):
        return reload(simulate, lambda: (*loader()[:2], "deixis"), notify_loaded)

    if reload is not None:
        mujoco.viewer._reload = reload_named
    try:
        handle = mujoco.viewer.launch_passive(framing_model(model, data, target), data, **kwargs)
    finally:
        if reload is not None:
            mujoco.viewer._reload = reload
    with handle.lock():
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

    from deixis.outputs.render import add_pointing_ray

    check_display()
    model = viewer_model()
    data = mujoco.MjData(model)
    data.qpos[:] = session.qpos
    show_target(model, data, None if session.target is None else np.array(session.target, float))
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
                target = None if session.target is None else np.array(session.target, float)
                show_target(model, data, target)
                mujoco.mj_forward(model, data)
                framed = None if session.view_target is None else np.array(session.view_target, float)
                if summary["frames"] == 0 or (framed is not None and (aimed_at is None
                                                                       or not np.allclose(framed, aimed_at))):
                    _aim(handle.cam, model, data, framed)  # first frame, and each new target: both in view
                    aimed_at = framed
                scene = handle.user_scn
                scene.ngeom = 0
                if target is not None and session.hand is not None:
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
