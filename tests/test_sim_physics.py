"""Batched physics views and heading-frame observations of the pointing environment, physics-step stability,
and PD damping outside the torque limits (``SimConfig.physics.pd_unclamped_damping``)."""

import mujoco
import numpy as np
import pytest

from deixis import transforms as tf
from deixis.body import humanoid
from deixis.errors import DeixisError
from deixis.sim import ActionMap, PointingVecEnv, SimConfig
from deixis.sim.demo_clips import pointing_clip
from deixis.sim.physics import BatchPhysics, build_model


def _moving_state(seed=0):
    h = humanoid()
    rng = np.random.default_rng(seed)
    qpos = h.qpos(np.array([0.3, -0.2, 0.95]), tf.quat_from_axis_angle(np.array([0.2, 0.1, 1.0]), 0.7),
                  h.rest_pose() + rng.uniform(-0.3, 0.3, 28))
    qvel = rng.normal(0, 0.5, 34)
    return qpos, qvel


def test_body_velocities_match_finite_differences():
    phys = BatchPhysics(2, 1 / 240, 8)
    qpos, qvel = _moving_state()
    phys.set_state(np.array([1]), qpos[None], qvel[None], qpos[None, 7:])
    lin, ang = phys.body_velocities()
    m = phys.model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_kinematics(m, d)
    p0, r0 = d.xpos[1:].copy(), d.xmat[1:].reshape(-1, 3, 3).copy()
    eps = 1e-7
    q = qpos.copy()
    mujoco.mj_integratePos(m, q, qvel, eps)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    assert np.allclose((d.xpos[1:] - p0) / eps, lin[1], atol=1e-5)
    r1 = d.xmat[1:].reshape(-1, 3, 3)
    w = np.array([tf.quat_to_axis_angle(tf.mat_to_quat(b @ a.T)) for a, b in zip(r0, r1)]) / eps
    assert np.allclose(w, ang[1], atol=1e-5)
    assert np.allclose(phys.body_pos[1], p0) and np.allclose(phys.body_rot[1], r0)


def test_standing_has_no_floor_contact_and_lying_does():
    h = humanoid()
    phys = BatchPhysics(2, 1 / 240, 8)
    standing = h.qpos(*h.standing_root(), h.rest_pose())
    lying = h.qpos(np.array([0.0, 0.0, 0.11]), tf.quat_from_axis_angle(np.array([1.0, 0, 0]), np.pi / 2),
                   h.rest_pose())
    phys.set_state(np.array([0, 1]), np.stack([standing, lying]), np.zeros((2, 34)), np.tile(h.rest_pose(), (2, 1)))
    assert phys.non_foot_floor_contact(0.005).tolist() == [False, True]


def test_observation_is_invariant_to_heading_and_position():
    clips = [pointing_clip("right")]
    env = PointingVecEnv(2, clips, SimConfig().with_updates(mode="amp", target_source="region"))
    env.reset(seed=0)
    qpos, qvel = _moving_state(1)
    yaw = tf.quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), 2.1)
    moved = qpos.copy()
    moved[:3] = tf.quat_rotate(yaw, qpos[:3]) + np.array([1.0, 2.0, 0.0])
    moved[3:7] = tf.quat_mul(yaw, qpos[3:7])
    vel = qvel.copy()
    vel[:3] = tf.quat_rotate(yaw, qvel[:3])  # world linear velocity turns; body-frame angular does not
    env.physics.set_state(np.array([0, 1]), np.stack([qpos, moved]), np.stack([qvel, vel]),
                          np.tile(qpos[7:], (2, 1)))
    target = np.array([1.5, 0.5, 1.4])
    env.target[0] = target
    env.target[1] = tf.quat_rotate(yaw, target) + np.array([1.0, 2.0, 0.0])
    env.hand[:] = 0
    obs = env._observe(env._kinematics())
    assert np.allclose(obs[0], obs[1], atol=1e-5)
    feats = env.current_amp_features()
    assert np.allclose(feats[0], feats[1], atol=1e-9)


@pytest.mark.slow
def test_default_physics_survives_wild_random_actions():
    # Neither the default 1/240 s x 8 nor 1/120 s x 4 blew up under random actions; 1/60 s x 2 does, often.
    clips = [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2)]
    rng = np.random.default_rng(0)
    failures = {}
    for name, physics in {"default": {}, "coarse": {"timestep": 1 / 120, "substeps": 4},
                          "too coarse": {"timestep": 1 / 60, "substeps": 2},
                          "too coarse, unclamped damping": {"timestep": 1 / 60, "substeps": 2,
                                                            "pd_unclamped_damping": 0.5}}.items():
        env = PointingVecEnv(32, clips, SimConfig().with_updates(**physics))
        env.reset(seed=0)
        for _ in range(150):
            env.step(rng.normal(0.0, 1.0, (32, 28)))
        failures[name] = env.physics_failures
        env.close()
    assert failures["default"] == 0 and failures["coarse"] == 0
    assert failures["too coarse"] > 0  # the check can see a blow-up
    # What blew 1/60 s up was saturation chatter (below): with half of kv outside the torque limits it holds.
    assert failures["too coarse, unclamped damping"] == 0


def test_unclamped_damping_moves_that_share_of_kv_to_the_joints():
    base, moved = build_model(1 / 240), build_model(1 / 240, 0.5)
    kv = -base.actuator_biasprm[:, 2]
    dofs = base.jnt_dofadr[base.actuator_trnid[:, 0]]
    assert kv.min() > 0 and np.allclose(-moved.actuator_biasprm[:, 2], 0.5 * kv)
    assert np.allclose(moved.dof_damping[dofs], base.dof_damping[dofs] + 0.5 * kv)
    # Gains and torque limits stay: the torque is unchanged wherever no actuator saturates.
    assert np.array_equal(moved.actuator_gainprm, base.actuator_gainprm)
    assert np.array_equal(moved.actuator_biasprm[:, :2], base.actuator_biasprm[:, :2])
    assert np.array_equal(moved.actuator_forcerange, base.actuator_forcerange)
    env = PointingVecEnv(1, None, SimConfig().with_updates(pd_unclamped_damping=0.5))
    assert np.array_equal(env.physics.model.dof_damping, moved.dof_damping)
    assert np.array_equal(PointingVecEnv(1).physics.model.dof_damping, base.dof_damping)


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), "0.5"])
def test_unclamped_damping_must_be_a_fraction(value):
    with pytest.raises(DeixisError, match="sim.physics.pd_unclamped_damping must be"):
        SimConfig().with_updates(pd_unclamped_damping=value)


def _floating(timestep, unclamped_damping):
    """The humanoid in the air with neither gravity nor contacts: only its PD actuators act."""
    model = build_model(timestep, unclamped_damping)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY | mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    h = humanoid()
    data.qpos[:] = h.qpos(np.array([0.0, 0.0, 5.0]), np.array([1.0, 0.0, 0.0, 0.0]), h.rest_pose())
    data.ctrl[:] = h.rest_pose()
    return model, data


def test_a_saturated_joint_keeps_the_moved_damping_in_the_implicit_step():
    # MuJoCo drops a saturated actuator's kv from d(force)/d(qvel) (the implicit step's damping); passive
    # joint damping stays. If MuJoCo ever kept it, pd_unclamped_damping would no longer be needed.
    damping = {}
    for share in (0.0, 0.5):
        model, data = _floating(1 / 240, share)
        ankle = model.actuator("right_ankle_y").id
        dof = model.jnt_dofadr[model.actuator_trnid[ankle, 0]]
        data.ctrl[ankle] += 0.5  # kp 400 * 0.5 rad = 200 N m, over the 90 N m limit
        mujoco.mj_step(model, data)
        assert data.actuator_force[ankle] == pytest.approx(model.actuator_forcerange[ankle, 1])
        deriv = np.zeros((model.nv, model.nv))
        mujoco.mju_sparse2dense(deriv, data.qDeriv, model.D_rownnz, model.D_rowadr, model.D_colind)
        damping[share] = -deriv[dof, dof]
    kv = -build_model(1 / 240).actuator_biasprm[ankle, 2]
    assert damping[0.0] == pytest.approx(1.0)  # the joint's own damping only
    assert damping[0.5] == pytest.approx(1.0 + 0.5 * kv)


def _ankle_speed_under_noisy_targets(timestep, unclamped_damping, control_steps=60):
    """RMS ankle speed (rad/s) of the floating humanoid under std-0.2 action noise around the rest pose."""
    model, data = _floating(timestep, unclamped_damping)
    h, actions, rng = humanoid(), ActionMap(0.1), np.random.default_rng(0)
    ankles = [i for i, name in enumerate(h.joint_names) if "ankle" in name]
    speeds = []
    for _ in range(control_steps):
        data.ctrl[:] = actions.to_targets(0.2 * rng.standard_normal(28))
        for _ in range(round(1 / 30 / timestep)):
            mujoco.mj_step(model, data)
            speeds.append(data.qvel[6:][ankles])
    return float(np.sqrt(np.mean(np.square(speeds))))


def test_unclamped_damping_removes_saturation_chatter_at_a_coarse_step():
    fine = _ankle_speed_under_noisy_targets(1 / 480, 0.5)
    coarse_clamped = _ankle_speed_under_noisy_targets(1 / 120, 0.0)
    coarse_unclamped = _ankle_speed_under_noisy_targets(1 / 120, 0.5)
    assert coarse_clamped > 3 * coarse_unclamped  # torques flipping between the limits every step
    assert coarse_unclamped == pytest.approx(fine, rel=0.2)  # converged: the step no longer matters


def test_pd_tracking_at_1_120_s_with_unclamped_damping_stays_up_like_the_default():
    clips = [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2, abduction=0.5)]
    imitation = {}
    for name, physics in {"default": {}, "coarse": {"timestep": 1 / 120, "substeps": 4,
                                                    "pd_unclamped_damping": 0.5}}.items():
        env = PointingVecEnv(2, clips, SimConfig().with_updates(**physics), autoreset=False)
        env.reset(seed=0, options={"clip": [0, 1], "init": "start"})
        rewards = []
        for _ in range(1000):
            *_, terminated, truncated, info = env.step(env.reference_tracking_action())
            assert not terminated.any(), name
            rewards.append(info["reward_imitation"])
            if truncated.all():
                break
        assert truncated.all(), name
        imitation[name] = np.mean(rewards)
    assert imitation["default"] > 0.9 and imitation["coarse"] == pytest.approx(imitation["default"], abs=0.01)
