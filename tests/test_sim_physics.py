"""Batched physics views and heading-frame observations of the pointing environment."""

import mujoco
import numpy as np

from deixis import transforms as tf
from deixis.body import humanoid
from deixis.sim import PointingVecEnv, SimConfig
from deixis.sim.demo_clips import pointing_clip
from deixis.sim.physics import BatchPhysics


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
    env = PointingVecEnv(2, clips, SimConfig(mode="amp", target_source="region"))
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


def test_default_physics_survives_wild_random_actions():
    # Neither the default 1/240 s x 8 nor 1/120 s x 4 blew up under random actions; 1/60 s x 2 does, often.
    clips = [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2)]
    rng = np.random.default_rng(0)
    failures = {}
    for name, physics in {"default": {}, "coarse": {"timestep": 1 / 120, "substeps": 4},
                          "too coarse": {"timestep": 1 / 60, "substeps": 2}}.items():
        env = PointingVecEnv(32, clips, SimConfig(**physics))
        env.reset(seed=0)
        for _ in range(150):
            env.step(rng.normal(0.0, 1.0, (32, 28)))
        failures[name] = env.physics_failures
        env.close()
    assert failures["default"] == 0 and failures["coarse"] == 0
    assert failures["too coarse"] > 0  # the check can see a blow-up
