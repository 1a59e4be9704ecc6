"""AMP on a toy problem: the discriminator separates reference from policy samples, and the style reward rises
as the policy learns to produce reference-like samples."""

import numpy as np
import pytest
import torch

from deixis.rl.amp import AMP, AMPConfig, ReplayBuffer, style_reward
from deixis.rl.ppo import PPO, PPOConfig, collect_rollout

REFERENCE_MEAN = np.array([0.6, -0.4])


class ReferenceGaussian:
    """Reference 'motion': 2-D samples around REFERENCE_MEAN."""

    def sample(self, n, rng):
        return REFERENCE_MEAN + 0.05 * rng.normal(size=(n, 2))


class ActionIsPoseEnv:
    """A vector env whose discriminator features are the action itself; episodes are truncated after 8 steps."""

    def __init__(self, n):
        self.n, self.t = n, np.zeros(n)

    def obs(self):
        return (self.t / 8.0)[:, None]

    def reset(self, seed=None):
        self.t[:] = 0
        return self.obs(), {}

    def step(self, actions):
        self.t += 1
        truncated = self.t >= 8
        final = self.obs().copy()
        self.t[truncated] = 0
        info = {"amp_obs": np.clip(actions, -1, 1), "final_obs": final}
        return self.obs(), np.zeros(self.n), np.zeros(self.n, bool), truncated, info


def test_style_reward_formula():
    d = torch.tensor([1.0, 0.0, -1.0, 3.0, -2.0])
    assert torch.allclose(style_reward(d), torch.tensor([1.0, 0.75, 0.0, 0.0, 0.0]))


def test_replay_buffer_keeps_the_latest_samples():
    buf = ReplayBuffer(5, 1)
    buf.add(np.arange(7.0)[:, None])
    assert buf.count == 5 and sorted(buf.data[:, 0]) == [2, 3, 4, 5, 6]
    other = ReplayBuffer(5, 1)
    other.load_state_dict(buf.state_dict())
    assert np.array_equal(other.data, buf.data) and other.next == buf.next


@pytest.mark.slow
def test_amp_toy_problem_discriminator_separates_and_style_reward_rises():
    torch.set_num_threads(1)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    env = ActionIsPoseEnv(32)
    ppo = PPO(1, 2, PPOConfig(actor_hidden=[32], critic_hidden=[32], init_std=0.1, learning_rate=3e-3,
                              epochs=4, minibatch_size=256, gamma=0.9))
    amp = AMP(2, AMPConfig(hidden=[64, 32], learning_rate=1e-3, batch_size=256, steps_per_iteration=10,
                           replay_size=4096))
    reference = ReferenceGaussian()
    obs, _ = env.reset()
    mean_style, separation = [], []
    for _ in range(25):
        features = []
        rollout, obs = collect_rollout(env, ppo, obs, steps=16, on_step=lambda info, *_: features.append(info["amp_obs"]))
        features = np.concatenate(features)
        stats = amp.update(features, reference, rng)
        separation.append(stats["disc_reference"] - stats["disc_policy"])
        style = amp.style_reward(features)
        mean_style.append(style.mean())
        rollout.rewards = torch.as_tensor(style.reshape(rollout.rewards.shape), dtype=torch.float32)
        ppo.update(rollout)

    # Early on, the policy (actions around 0) is easy to tell from the reference.
    assert max(separation[:5]) > 1.0
    ref_d = amp.logits(torch.as_tensor(amp.normalizer.normalize(reference.sample(512, rng)))).mean().item()
    far_d = amp.logits(torch.as_tensor(amp.normalizer.normalize(np.zeros((512, 2))))).mean().item()
    assert ref_d > far_d
    # The policy moved towards the reference, and the style reward rose with it.
    actions, *_ = ppo.act(env.obs(), deterministic=True)
    assert np.linalg.norm(actions.numpy().mean(0) - REFERENCE_MEAN) < 0.25
    assert np.mean(mean_style[-5:]) > np.mean(mean_style[:3]) + 0.2, mean_style


class ConstantReference:
    """A reference whose features never vary, like a synthetic pelvis that stays put."""

    def sample(self, n, rng):
        return np.zeros((n, 4), dtype=np.float32)


@pytest.mark.parametrize("noise, separable", [(0.0, True), (0.05, False)])
def test_instance_noise_hides_offsets_below_its_size(noise, separable):
    # The policy sits 5 mm off a constant reference: a near-perfect imitator. Without noise the discriminator
    # tells them apart perfectly (style reward ~0); with 5 cm of noise it cannot, and the style reward stays high.
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    amp = AMP(4, AMPConfig(hidden=[64, 32], learning_rate=1e-3, batch_size=256, steps_per_iteration=10,
                           replay_size=4096, input_noise=noise), feature_scale=np.ones(4))
    policy = np.full((512, 4), 0.005, dtype=np.float32)
    for _ in range(30):
        stats = amp.update(policy + rng.normal(0, 1e-4, policy.shape).astype(np.float32), ConstantReference(), rng)
    style = amp.style_reward(policy).mean()
    if separable:
        assert stats["disc_accuracy"] > 0.95 and style < 0.2
    else:
        assert stats["disc_accuracy"] < 0.75 and style > 0.5
