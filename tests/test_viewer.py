"""The interactive viewer: the live session and clip playback that feed the window, the window loop (with a
stand-in for MuJoCo's window, which needs a display), the pointing ray under each rule (shared with the videos
and the browser viewer), and the clear error on a headless machine."""

import threading

import mujoco
import numpy as np
import pytest

from deixis.body import humanoid
from deixis.cli import main
from deixis.outputs import viewer
from deixis.outputs.live import (KEY_BACKSPACE, KEY_DOWN, KEY_ENTER, KEY_RIGHT, KEY_SPACE, KEY_UP, RANDOM_TARGET_BOX,
                                 ClipPlayback, Goal, LiveSession)
from deixis.rl.policy import load_policy
from deixis.sim.demo_clips import pointing_clip


@pytest.fixture(scope="module")
def session():
    goals = [Goal(np.array([2.0, -0.5, 1.4]), "right", "first"), Goal(np.array([1.8, 0.8, 1.2]), "left", "second")]
    s = LiveSession(load_policy("dm32"), goals, episode_s=1.0, hold_s=0.2)
    yield s
    s.close()


def rest_qpos():
    h = humanoid()
    return h.qpos(*h.standing_root(), h.rest_pose())


def test_live_session_runs_the_policy_and_restarts_after_the_hold(session):
    session.handle_key(KEY_BACKSPACE)
    start = session.step()  # applies the restart, then one control step
    assert session.ended_for == -1
    for _ in range(29):
        qpos = session.step()
    assert session.ended_for >= 0 and not session.fell  # 1 s episode at 30 Hz: over, holding
    assert np.abs(qpos[7:] - start[7:]).max() > 0.05  # the policy moved the body
    assert "holding" in session.status() and "(2.00, -0.50, 1.40) m" in session.status()
    for _ in range(7):  # 0.2 s hold = 6 steps, then a fresh episode from rest
        session.step()
    assert session.ended_for == -1
    np.testing.assert_allclose(session.qpos[7:], rest_qpos()[7:], atol=0.05)


def test_keys_change_goal_hand_and_pause(session):
    session.handle_key(KEY_UP)
    session.step()
    assert session.goal.label == "second" and session.hand == "left"
    session.handle_key(KEY_RIGHT)
    session.step()
    assert session.hand == "right" and np.allclose(session.target, [1.8, 0.8, 1.2])
    session.handle_key(KEY_SPACE)
    frozen = session.step()
    assert session.paused and np.array_equal(session.step(), frozen)
    session.handle_key(KEY_SPACE)
    assert not np.array_equal(session.step(), frozen)
    session.handle_key(KEY_ENTER)
    session.step()
    (x0, x1), (y0, y1), (z0, z1) = RANDOM_TARGET_BOX
    x, y, z = session.target
    assert x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1
    assert session.hand == ("left" if y > 0 else "right") and session.goal.label == "random target"
    session.handle_key(KEY_DOWN)  # back to the list: the one before "second"
    session.step()
    assert session.goal.label == "first"
    session.handle_key(KEY_DOWN)  # and round
    session.step()
    assert session.goal.label == "second"


def test_clip_playback_follows_the_clip_and_shows_the_target_while_moving():
    clip = pointing_clip("right", elevation=1.5)
    play = ClipPlayback(clip, "demo")
    movement = clip.movements[0]
    poses, targets = [], []
    steps = int(np.ceil(clip.duration / play.dt)) + 3
    for _ in range(steps):
        poses.append(play.step())
        targets.append(play.target)
    root, quat, joints = clip.sample(np.array([play.dt]))
    np.testing.assert_allclose(poses[0], np.concatenate([root[0], quat[0], joints[0]]))
    moving = [(k + 1) * play.dt for k in range(steps) if targets[k] is not None]
    assert min(moving) >= movement.start - 1e-9 and max(moving) <= movement.end + 1e-9
    np.testing.assert_allclose(next(t for t in targets if t is not None), clip.targets[0].position)
    assert play.time < 4 * play.dt  # it looped back to the start


class FakeWindow:
    """What run_window uses of MuJoCo's passive viewer handle; closes itself after a few frames. Like MuJoCo's,
    its lock is not reentrant, and set_texts and sync take it themselves: called under it, they would hang."""

    def __init__(self, model, frames=3, data=None):
        self.model, self.data = model, data
        self.user_scn = mujoco.MjvScene(model, maxgeom=10)
        self.cam = mujoco.MjvCamera()
        self.frames, self.synced, self.texts = frames, 0, None
        self._lock = threading.Lock()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def is_running(self):
        return self.synced < self.frames

    def lock(self):
        return self._lock

    def set_texts(self, texts):
        assert not self._lock.locked(), "set_texts under handle.lock(): MuJoCo's viewer would deadlock"
        self.texts = texts

    def sync(self):
        assert not self._lock.locked(), "sync under handle.lock(): MuJoCo's viewer would deadlock"
        self.synced += 1


def test_window_loop_draws_target_and_pointing_ray(session, monkeypatch):
    import mujoco.viewer

    monkeypatch.setenv("DISPLAY", ":0")
    windows = []

    def launch_passive(model, data, key_callback=None, show_left_ui=True, show_right_ui=True):
        assert key_callback == session.handle_key and not show_left_ui and not show_right_ui
        windows.append(FakeWindow(model, data=data))
        return windows[0]

    monkeypatch.setattr(mujoco.viewer, "launch_passive", launch_passive)
    summary = viewer.run_window(session, realtime=False)
    window = windows[0]
    assert window.synced == 3 and summary["frames"] == 3
    # The target is a body of the window's model, where the window's first frame draws it (the scene's user
    # geoms reach the window only at its first sync): shown, at the session's target.
    model, data = window.model, window.data
    target_geom = model.geom(viewer.VIEW_TARGET).id
    assert model.geom_contype[target_geom] == model.geom_conaffinity[target_geom] == 0
    np.testing.assert_allclose(data.geom_xpos[target_geom], session.target, atol=1e-9)
    assert model.nq == humanoid().model.nq and model.nbody == humanoid().model.nbody + 1
    assert window.user_scn.ngeom == 1  # the pointing ray (dm32's: the forearm's)
    assert window.user_scn.geoms[0].type == mujoco.mjtGeom.mjGEOM_CAPSULE
    # The model the window loads frames the character and the target as its default free camera (what MuJoCo's
    # viewer aligns to when it loads a model under a name), with the humanoid's depth range.
    aligned = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, aligned)
    expected = viewer.view_camera(mujoco_chest(session.qpos), session.target)
    np.testing.assert_allclose(aligned.lookat, expected[0], atol=0.05)
    assert (aligned.distance, aligned.azimuth, aligned.elevation) == pytest.approx(expected[1:], rel=0.05, abs=1)
    rest = humanoid().model
    assert model.vis.map.znear * model.stat.extent == pytest.approx(rest.vis.map.znear * rest.stat.extent)
    assert model.vis.map.zfar * model.stat.extent == pytest.approx(rest.vis.map.zfar * rest.stat.extent)
    (_, _, status, _), (_, _, keys, actions) = window.texts
    assert session.policy.name in status and "Up / Down" in keys and "next / previous target" in actions
    assert session.rule == "forearm" and "forearm-target angle" in status
    assert summary["last"]["status"] == status and summary["last"]["fingertip_to_target_m"] > 0
    lookat, distance, azimuth, elevation = viewer.view_camera(
        mujoco_chest(session.qpos), session.target)
    np.testing.assert_allclose(window.cam.lookat, lookat, atol=0.05)  # aimed at the character and the target


def raised_arm_data(hand="right"):
    """MuJoCo data (and the deixis Pose) of the rest pose with ``hand``'s arm raised forward and bent a little,
    so that the forearm and the eye-fingertip line point different ways."""
    h = humanoid()
    joints = h.rest_pose()
    joints[h.joint(f"{hand}_shoulder_y")] = -1.2
    joints[h.joint(f"{hand}_elbow")] = 0.5
    root_pos, root_quat = h.standing_root()
    data = mujoco.MjData(h.model)
    data.qpos[:] = h.qpos(root_pos, root_quat, joints)
    mujoco.mj_kinematics(h.model, data)
    return data, h.fk(root_pos, root_quat, joints)


@pytest.mark.parametrize("rule", ["forearm", "eye_fingertip"])
def test_pointing_ray_runs_from_the_rules_tip_along_its_line_as_far_as_the_target(rule):
    from deixis.pointing import rule_points
    from deixis.outputs.render import pointing_ray, ray_points

    data, pose = raised_arm_data()
    target = np.array([-1.5, -1.0, 1.2])  # behind: far off the ray, so a wrong line would show
    origin, tip = ray_points(data, "right", rule)
    np.testing.assert_allclose(np.stack([origin, tip]), np.stack(rule_points(pose, "right", rule)), atol=1e-9)
    start, end = pointing_ray(data, "right", target, rule)
    np.testing.assert_allclose(start, tip)
    along = (tip - origin) / np.linalg.norm(tip - origin)
    np.testing.assert_allclose((end - start) / np.linalg.norm(end - start), along, atol=1e-9)
    assert np.linalg.norm(end - start) == pytest.approx(np.linalg.norm(target - tip))
    other_rule = "forearm" if rule == "eye_fingertip" else "eye_fingertip"
    other = pointing_ray(data, "right", target, other_rule)
    assert np.linalg.norm(other - np.stack([start, end])) > 0.1  # the two rules draw different rays
    with pytest.raises(ValueError, match="unknown pointing rule"):
        pointing_ray(data, "right", target, "nose")


def test_window_draws_the_eye_fingertip_ray_and_names_it(eye_rule_policy, monkeypatch):
    import mujoco.viewer

    from deixis.outputs.render import pointing_ray

    monkeypatch.setenv("DISPLAY", ":0")
    windows = []

    def launch_passive(model, data, **kwargs):
        windows.append(FakeWindow(model))
        return windows[0]

    monkeypatch.setattr(mujoco.viewer, "launch_passive", launch_passive)
    eye = LiveSession(load_policy(eye_rule_policy), [Goal(np.array([2.0, -0.5, 1.4]), "right", "first")])
    try:
        assert eye.rule == "eye_fingertip"
        summary = viewer.run_window(eye, realtime=False)
        (_, _, status, _), _ = windows[0].texts
        assert "eye-fingertip-target angle" in status and "forearm" not in status
        assert summary["last"]["status"] == status
        data = mujoco.MjData(humanoid().model)
        data.qpos[:] = eye.qpos
        mujoco.mj_kinematics(humanoid().model, data)
        ray = windows[0].user_scn.geoms[0]  # the target is a body of the window's model
        assert ray.type == mujoco.mjtGeom.mjGEOM_CAPSULE
        for rule, close in (("eye_fingertip", True), ("forearm", False)):  # the capsule's middle is the ray's
            middle = pointing_ray(data, "right", eye.target, rule).mean(axis=0)
            assert np.allclose(ray.pos, middle, atol=1e-4) == close, rule
    finally:
        eye.close()


def mujoco_chest(qpos):
    model = humanoid().model
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return data.xpos[model.body("chest").id].copy()


def in_view(point, lookat, distance, azimuth, elevation, fovy=45.0, aspect=1.3):
    """Whether ``point`` falls inside the image of MuJoCo's free camera (vertical field of view ``fovy``)."""
    az, el = np.radians(azimuth), np.radians(elevation)
    forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    v = np.asarray(point, float) - (np.asarray(lookat) - distance * forward)
    depth, half = v @ forward, np.tan(np.radians(fovy) / 2)
    return depth > 0.3 and abs(v @ right) / depth < half * aspect and abs(v @ up) / depth < half


@pytest.mark.parametrize("target", [(2.0, -0.9, 1.45), (1.0, 1.5, 0.5), (2.5, 1.5, 2.0), (0.3, -2.0, 1.2),
                                    (-1.5, 0.5, 1.0), (0.0, 0.0, 2.5), (4.0, 0.0, 0.1)])
def test_first_camera_shows_the_whole_character_and_the_target(target):
    qpos = rest_qpos()
    chest = mujoco_chest(qpos)
    camera = viewer.view_camera(chest, np.array(target))
    head, feet = chest + [0, 0, 0.55], np.array([chest[0], chest[1], 0.0])
    for point in (target, chest, head, feet, feet + [0, 0.3, 0], feet - [0, 0.3, 0]):
        assert in_view(point, *camera), (point, camera)
    assert camera[1] < 12.0  # not so far back that the character is a speck


def test_view_without_a_display_says_what_to_do(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(viewer.sys, "platform", "linux")
    assert main(["view", "dm32"]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "deixis render" in err and "Traceback" not in err


def test_view_command_builds_the_session_it_is_asked_for(tmp_path, monkeypatch, capsys):
    from deixis.motion.c3d import MarkerTake, write_c3d
    from deixis.motion.npz import write_npz

    monkeypatch.setenv("DISPLAY", ":0")
    shown = []
    monkeypatch.setattr(viewer, "run_window", lambda session, realtime=True, seconds=None: shown.append(session) or {})
    clip = pointing_clip("left", elevation=1.2)
    write_npz(clip, tmp_path / "take.npz")
    assert main(["view", "--clip", str(tmp_path / "take.npz")]) == 0
    assert isinstance(shown[-1], ClipPlayback) and shown[-1].clip.n_frames == clip.n_frames
    assert main(["view", "dm32", "--target", "2", "-0.4", "1.5"]) == 0
    live = shown[-1]
    assert isinstance(live, LiveSession) and live.goal.label == "your target" and live.hand == "right"
    assert len(live.goals) == 13  # yours, then the 12 held-out targets
    markers = MarkerTake(100.0, ["a"], np.zeros((5, 1, 3)))
    write_c3d(markers, tmp_path / "m.c3d")
    capsys.readouterr()
    assert main(["view", "--clip", str(tmp_path / "m.c3d")]) == 2
    assert "marker take has no skeleton" in capsys.readouterr().err


def test_pacer_advances_by_the_wall_clock_and_says_when_it_lags():
    """Each frame advances the control steps that came due since the last; a frame late by more than a second
    lets the excess go (no burst), and the real-time factor then says the motion lagged."""
    now = [0.0]
    pacer = viewer.Pacer(1 / 30, clock=lambda: now[0])
    steps = []
    for t in (0.0, 0.1, 0.5, 0.5, 3.0, 3.1):
        now[0] = t
        steps.append(pacer.advance())
    assert steps == [0, 3, 12, 0, 30, 3]  # 2.5 s late: 1 s of it simulated, 1.5 s let go
    fps, factor = pacer.rates()
    assert fps == pytest.approx(5 / 3.1) and factor == pytest.approx(48 / 30 / 3.1)
    assert "x real time" in pacer.status()
    steady = viewer.Pacer(1 / 30, clock=lambda: now[0])
    for k in range(40):
        now[0] = 10 + k / 5  # 5 frames/s: 6 steps a frame, in real time
        steady.advance()
    assert steady.steps == 39 * 6 and steady.status() == "5.0 frames/s, motion in real time"


def test_the_viewers_target_sphere_moves_with_the_target_and_waits_out_of_sight_without_one():
    model = viewer.viewer_model()
    data = mujoco.MjData(model)
    sphere = model.geom(viewer.VIEW_TARGET).id
    viewer.show_target(model, data, None)
    mujoco.mj_forward(model, data)
    far = model.vis.map.zfar * model.stat.extent
    assert np.linalg.norm(data.geom_xpos[sphere]) > far  # beyond the far clip plane, and so is its reflection
    viewer.show_target(model, data, np.array([1.0, -0.5, 1.2]))
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.geom_xpos[sphere], [1.0, -0.5, 1.2])
    # the humanoid is the same: its bodies keep their ids and the rest pose its kinematics
    h = humanoid()
    assert [model.body(i).name for i in range(h.model.nbody)] == [h.model.body(i).name for i in range(h.model.nbody)]
