"""The discriminator told the target (sim.amp.condition_on_target, design D68): the policy's and the references'
target features are the same function of pose and target, and they say where the target is, not where the world is."""

import numpy as np
import pytest

from deixis import transforms as tf
from deixis.errors import DeixisError
from deixis.sim import AMP_FEATURE_DIM, AMPReferenceSampler, PointingVecEnv, SimConfig
from deixis.sim.amp import TARGET_FEATURE_DIM, clip_amp_features, target_features
from deixis.sim.demo_clips import pointing_clip
from deixis.sim.reference import clip_target


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right"), pointing_clip("left")]


def test_target_features_turn_with_the_body_not_the_world():
    root = np.array([[0.3, -0.2, 0.9]])
    yaw = np.radians(70.0)
    turn = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])  # (w, x, y, z) about +z
    target = np.array([2.0, 1.0, 1.5])
    facing_x = target_features(root, np.array([[1.0, 0.0, 0.0, 0.0]]), target)
    # the target straight ahead and up of a body facing +x reads ahead and up
    ahead = target_features(root, np.array([[1.0, 0.0, 0.0, 0.0]]), root[0] + [1.0, 0.0, 1.0])
    assert np.allclose(ahead, [[np.sqrt(0.5), 0.0, np.sqrt(0.5)]])
    # body and target turned together about the vertical: the same features
    turned = target_features(tf.quat_rotate(turn, root), turn[None], tf.quat_rotate(turn, target))
    assert np.allclose(facing_x, turned, atol=1e-12) and np.isclose(np.linalg.norm(facing_x), 1.0)
    # the body alone turned: the target moves the other way in its frame
    assert not np.allclose(facing_x, target_features(root, turn[None], target))


def test_env_and_reference_clip_agree_on_conditioned_features(clips):
    cfg = SimConfig().with_updates(mode="amp", rsi_probability=1.0, condition_on_target=True)
    env = PointingVecEnv(4, clips, cfg)
    env.reset(seed=3)
    assert np.allclose(env.target, [clip_target(clips[c]) for c in env.clip_id])  # each env at its clip's target
    rows = env.reference.frames(env.clip_id, env.ref_time)
    offsets = env.reference.offsets
    expected = np.array([clip_amp_features(clips[c], clip_target(clips[c]))[r - offsets[c]]
                         for c, r in zip(env.clip_id, rows)])
    got = env.current_amp_features()
    assert got.shape == (4, AMP_FEATURE_DIM + TARGET_FEATURE_DIM)
    assert np.allclose(got, expected, atol=1e-9)
    _, _, _, _, info = env.step(np.zeros((4, 28)))
    assert info["amp_obs"].shape == (4, 2 * (AMP_FEATURE_DIM + TARGET_FEATURE_DIM))
    # moving the goal moves the features' last three numbers only
    before = env.current_amp_features()
    env.set_goal(np.array([-1.0, 2.0, 0.5]))
    after = env.current_amp_features()
    assert np.array_equal(before[:, :AMP_FEATURE_DIM], after[:, :AMP_FEATURE_DIM])
    assert not np.allclose(before[:, AMP_FEATURE_DIM:], after[:, AMP_FEATURE_DIM:])


def test_sampler_carries_each_clips_own_target_and_refuses_a_clip_without_one(clips):
    sampler = AMPReferenceSampler(clips, control_dt=1 / 30, amp_frames=2, condition_on_target=True)
    per_frame = AMP_FEATURE_DIM + TARGET_FEATURE_DIM
    assert sampler.dim == 2 * per_frame and sampler.feature_scale.shape == (sampler.dim,)
    samples = sampler.sample(40, np.random.default_rng(0)).reshape(40, 2, per_frame)
    feats = np.concatenate([clip_amp_features(c, clip_target(c)) for c in clips])
    assert np.min(np.abs(samples[:, 0, None] - feats[None]).max(-1), axis=1).max() < 1e-12
    plain = AMPReferenceSampler(clips, control_dt=1 / 30, amp_frames=2)
    assert plain.dim == 2 * AMP_FEATURE_DIM
    bare = pointing_clip("right")
    bare.targets, bare.movements = [], []
    with pytest.raises(DeixisError, match="no target"):
        AMPReferenceSampler([bare], condition_on_target=True)


@pytest.mark.parametrize("told", [True, False])
def test_told_the_target_a_discriminator_charges_a_pose_meant_for_another_target(clips, told):
    # "Policy" samples are the references' own frames, each shown with the other clip's target: a right-hand
    # point at the left-hand clip's target and vice versa. Told the target, the discriminator tells them from the
    # references and their style reward falls; untold, the samples are the references and it cannot.
    import torch

    from deixis.rl.amp import AMP, AMPConfig

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    sampler = AMPReferenceSampler(clips, control_dt=1 / 30, amp_frames=2, condition_on_target=True)
    per_frame = AMP_FEATURE_DIM + TARGET_FEATURE_DIM
    swapped = [clip_amp_features(c, clip_target(o)) for c, o in zip(clips, clips[::-1])]
    frames = np.concatenate([np.concatenate([f[:-4], f[4:]], axis=1) for f in swapped])  # 2 frames, 1 step apart
    if not told:  # drop the target features: the discriminator sees poses alone, as before D68
        keep = np.concatenate([np.arange(k * per_frame, k * per_frame + AMP_FEATURE_DIM) for k in range(2)])

        class Untold:
            def sample(self, n, rng):
                return sampler.sample(n, rng)[:, keep]
        reference, frames = Untold(), frames[:, keep]
    else:
        reference = sampler
    amp = AMP(frames.shape[1], AMPConfig(hidden=[64, 32], learning_rate=1e-3, batch_size=256, steps_per_iteration=10,
                                         replay_size=4096), feature_scale=np.ones(frames.shape[1]))
    for _ in range(20):
        stats = amp.update(frames[rng.integers(len(frames), size=512)], reference, rng)
    style_swapped = amp.style_reward(frames.astype(np.float32)).mean()
    style_reference = amp.style_reward(reference.sample(512, rng).astype(np.float32)).mean()
    if told:
        assert stats["disc_accuracy"] > 0.85 and style_swapped < style_reference - 0.15
    else:
        assert stats["disc_accuracy"] < 0.7 and abs(style_swapped - style_reference) < 0.15
