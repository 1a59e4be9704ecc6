"""PPO: GAE with time-limit bootstrapping, the observation normaliser, and learning Pendulum-v1."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.vector import AutoresetMode

from deixis.rl.normalizer import RunningNormalizer
from deixis.rl.ppo import PPO, PPOConfig, collect_rollout, compute_gae


def test_gae_bootstraps_truncation_but_not_termination():
    rewards = torch.ones(3, 2)
    values = torch.zeros(3, 2)
    # env 0 is truncated at t=1 with V(final obs)=10; env 1 terminates at t=1.
    next_values = torch.tensor([[0.0, 0.0], [10.0, 0.0], [0.0, 0.0]])
    dones = torch.tensor([[False, False], [True, True], [False, False]])
    adv, ret = compute_gae(rewards, values, next_values, dones, gamma=0.5, lam=1.0)
    assert adv[1, 0] == pytest.approx(1 + 0.5 * 10)   # bootstrapped from the final observation
    assert adv[1, 1] == pytest.approx(1.0)              # a fall ends the return
    assert adv[0, 0] == pytest.approx(1 + 0.5 * adv[1, 0])
    assert adv[2, 0] == pytest.approx(1.0)              # a new episode does not see the old one
    assert torch.equal(ret, adv + values)


def test_normalizer_matches_batch_statistics():
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, 2.0, size=(1000, 4))
    norm = RunningNormalizer(4)
    for chunk in np.array_split(data, 7):
        norm.update(chunk)
    assert np.allclose(norm.mean, data.mean(0))
    assert np.allclose(norm.var, data.var(0))
    z = norm.normalize(data)
    assert abs(z.mean()) < 1e-6 + 1e-2 and abs(z.std() - 1) < 1e-2


def test_actor_starts_at_action_zero():
    ppo = PPO(5, 3, PPOConfig(actor_hidden=[16], critic_hidden=[16]))
    actions, *_ = ppo.act(np.random.default_rng(0).normal(size=(4, 5)), deterministic=True)
    assert torch.equal(actions, torch.zeros(4, 3))


def _pendulum(n: int):
    return gym.make_vec("Pendulum-v1", num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP},
                        wrappers=[lambda e: gym.wrappers.RescaleAction(e, -1.0, 1.0)])


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.slow
def test_ppo_solves_pendulum_within_40k_steps():
    torch.manual_seed(0)
    torch.set_num_threads(1)
    config = PPOConfig(actor_hidden=[64, 64], critic_hidden=[64, 64], activation="tanh", init_std=1.0,
                       learn_std=True, learning_rate=2e-3, gamma=0.9, gae_lambda=0.95, epochs=10,
                       minibatch_size=256, reward_scale=0.1, action_bound_coef=0.0, max_grad_norm=0.5)
    env = _pendulum(8)
    ppo = PPO(3, 1, config)
    obs, _ = env.reset(seed=0)
    ppo.update_normalizer(obs)
    samples = 0
    while samples < 40_000:
        rollout, obs = collect_rollout(env, ppo, obs, steps=128)
        ppo.update(rollout)
        samples += rollout.num_samples
    assert samples <= 41_000

    # Deterministic evaluation on unseen start states: one full 200-step episode per env.
    test_env = _pendulum(8)
    obs, _ = test_env.reset(seed=123)
    returns = np.zeros(8)
    for _ in range(200):
        actions, *_ = ppo.act(obs, deterministic=True)
        obs, reward, *_ = test_env.step(actions.numpy())
        returns += reward
    assert returns.mean() > -300, returns
