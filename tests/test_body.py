import mujoco
import numpy as np
import pytest

from deixis.body import N_JOINTS, Pose, humanoid


@pytest.fixture(scope="module")
def h():
    return humanoid()


def test_layout_matches_design(h):
    m = h.model
    assert len(h.body_names) == 15
    assert m.nq == 35 and m.nv == 34 and m.nu == N_JOINTS == 28
    assert h.mass.sum() == pytest.approx(45.0)
    for side in ("right", "left"):
        for site in (f"{side}_fingertip", f"{side}_eye"):
            assert site in h.site_names
    assert "eye" in h.site_names
    lo, hi = h.joint_ranges[h.joint("right_elbow")]
    assert lo == pytest.approx(0.0) and hi == pytest.approx(np.deg2rad(160))


def test_fk_matches_mujoco_for_random_poses(h):
    rng = np.random.default_rng(0)
    m = h.model
    d = mujoco.MjData(m)
    n = 8
    joints = rng.uniform(h.joint_ranges[:, 0], h.joint_ranges[:, 1], size=(n, N_JOINTS))
    root_pos = rng.normal(size=(n, 3))
    root_quat = rng.normal(size=(n, 4))
    root_quat /= np.linalg.norm(root_quat, axis=1, keepdims=True)
    pose = h.fk(root_pos, root_quat, joints)
    for i in range(n):
        d.qpos[:] = np.concatenate([root_pos[i], root_quat[i], joints[i]])
        mujoco.mj_kinematics(m, d)
        np.testing.assert_allclose(pose.body_pos[i], d.xpos[1:], atol=1e-10)
        np.testing.assert_allclose(pose.body_rot[i], d.xmat[1:].reshape(-1, 3, 3), atol=1e-10)
        np.testing.assert_allclose(pose.site_pos[i], d.site_xpos, atol=1e-10)
        mujoco.mj_comPos(m, d)
        np.testing.assert_allclose(h.com(pose)[i], d.subtree_com[1], atol=1e-10)


def test_mirror_is_an_involution_and_reflects_positions(h):
    rng = np.random.default_rng(1)
    joints = rng.uniform(h.joint_ranges[:, 0], h.joint_ranges[:, 1], size=(4, N_JOINTS)) * 0.3
    np.testing.assert_allclose(h.mirror_joints(h.mirror_joints(joints)), joints)
    root_pos, root_quat = np.array([0.1, 0.2, 0.9]), np.array([0.9, 0.1, 0.2, 0.3]) / np.linalg.norm([0.9, 0.1, 0.2, 0.3])
    pose = h.fk(root_pos, root_quat, joints)
    mp, mq = h.mirror_root(root_pos, root_quat)
    mirrored = h.fk(mp, mq, h.mirror_joints(joints))
    swap = [h.body(n.replace("right_", "@").replace("left_", "right_").replace("@", "left_")) for n in h.body_names]
    np.testing.assert_allclose(mirrored.body_pos[:, swap], pose.body_pos * [1, -1, 1], atol=1e-10)


def test_rest_pose_is_within_ranges_and_arms_down(h):
    q = h.rest_pose()
    assert np.all(q >= h.joint_ranges[:, 0]) and np.all(q <= h.joint_ranges[:, 1])
    pose = h.fk(*h.standing_root(), q)
    for side in ("right", "left"):
        wrist = pose.body_pos[h.body(f"{side}_wrist")]
        assert wrist[2] < 1.0  # hands hang below the hips' height + a bit
    tpose = h.fk(*h.standing_root(), h.t_pose())
    assert tpose.body_pos[h.body("right_wrist"), 2] == pytest.approx(1.37, abs=0.02)


def test_pd_hold_of_rest_pose_stands_for_ten_seconds(h):
    m = h.model
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    d = mujoco.MjData(m)
    root_pos, root_quat = h.standing_root()
    q = h.rest_pose()
    d.qpos[:] = h.qpos(root_pos, root_quat, q)
    d.ctrl[:] = q
    mujoco.mj_forward(m, d)
    z0 = d.qpos[2]
    steps = int(round(10.0 / m.opt.timestep))
    heights = np.empty(steps)
    for i in range(steps):
        mujoco.mj_step(m, d)
        heights[i] = d.qpos[2]
    assert np.all(np.isfinite(d.qpos))
    assert np.max(np.abs(heights - z0)) < 0.02


def test_poses_index_and_stack_along_their_leading_axes():
    h = humanoid()
    root_pos, root_quat = h.standing_root()
    joints = np.stack([h.rest_pose() + 0.1 * k for k in range(3)])
    every = h.fk(np.tile(root_pos, (3, 1)), np.tile(root_quat, (3, 1)), joints)
    one = every[1:2]
    np.testing.assert_array_equal(one.site_pos, h.fk(root_pos[None], root_quat[None], joints[1:2]).site_pos)
    stacked = Pose.concatenate([every[2:3], every[0:1]])
    for field in ("body_pos", "body_rot", "site_pos", "site_rot"):
        np.testing.assert_array_equal(getattr(stacked, field), getattr(every, field)[[2, 0]])
