"""One PPO update and one AMP discriminator step against their formulas, written out here independently (the
clipped surrogate in its two-case form, Gaussian log-densities by hand): what any retraining learns rests on
them. Seconds, where the learning tests (Pendulum, AMP's toy problem) take minutes.

The step is checked with plain SGD in place of Adam: Adam's first step is about lr * sign(gradient) whatever the
loss's scale, so it would not see a changed weight between the terms; SGD's step is the gradient itself."""

import copy
import math

import numpy as np
import pytest
import torch

from deixis.rl.amp import AMP, AMPConfig
from deixis.rl.ppo import PPO, PPOConfig, RolloutBuffer, collect_rollout, compute_gae, final_observations

T, N, OBS, ACT = 4, 3, 3, 2


def sgd(params, lr):
    return torch.optim.SGD(params, lr=lr)


def gaussian_logp(a, mean, log_std):
    return (-0.5 * ((a - mean) / log_std.exp()) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)


def make_ppo(**changes):
    torch.manual_seed(0)
    config = PPOConfig(**{**dict(actor_hidden=[8], critic_hidden=[8], init_std=0.5, learn_std=True,
                                 learning_rate=1e-2, gamma=0.9, gae_lambda=0.8, clip_ratio=0.2, epochs=1,
                                 minibatch_size=T * N, value_coef=0.5, entropy_coef=0.01, action_bound_coef=10.0,
                                 max_grad_norm=1e6, reward_scale=2.0), **changes})
    ppo = PPO(OBS, ACT, config)
    ppo.optimizer = sgd([*ppo.actor.parameters(), *ppo.critic.parameters()], config.learning_rate)
    with torch.no_grad():  # mean actions away from 0, one of them past the bound of 1
        ppo.actor.mean_net[-1].bias.copy_(torch.tensor([1.4, -0.3]))
        ppo.actor.mean_net[-1].weight.normal_(0.0, 0.3)
    return ppo


def make_rollout(ppo):
    g = torch.Generator().manual_seed(1)
    obs = torch.randn(T, N, OBS, generator=g)
    actions = torch.randn(T, N, ACT, generator=g)
    with torch.no_grad():
        logp = gaussian_logp(actions, ppo.actor(obs), ppo.actor.log_std)
    old_logp = logp + 0.4 * torch.randn(T, N, generator=g)  # ratios on both sides of the clip range
    dones = torch.zeros(T, N, dtype=torch.bool)
    dones[1, 0] = dones[3, 2] = True
    return RolloutBuffer(obs=obs, actions=actions, logp=old_logp, values=torch.randn(T, N, generator=g),
                   rewards=torch.rand(T, N, generator=g), next_values=torch.randn(T, N, generator=g), dones=dones,
                   raw_obs=np.asarray(obs.numpy(), float) * 2.0 + 1.0)


def expected_ppo_step(ppo, rollout):
    """(losses, parameters after the step) of one full-batch PPO step, from the formulas."""
    c, ref = ppo.config, copy.deepcopy(ppo)
    adv, ret = compute_gae(rollout.rewards * c.reward_scale, rollout.values, rollout.next_values, rollout.dones,
                           c.gamma, c.gae_lambda)
    adv, ret = adv.flatten(), ret.flatten()
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    obs, actions = rollout.obs.flatten(0, 1), rollout.actions.flatten(0, 1)
    mean = ref.actor(obs)
    log_ratio = gaussian_logp(actions, mean, ref.actor.log_std) - rollout.logp.flatten()
    ratio = log_ratio.exp()
    eps = c.clip_ratio
    # the clipped surrogate: a positive advantage gains up to 1 + eps, a negative one down to 1 - eps
    surrogate = torch.where(adv >= 0, torch.minimum(ratio, torch.tensor(1 + eps)),
                            torch.maximum(ratio, torch.tensor(1 - eps))) * adv
    policy_loss = -surrogate.mean()
    value_loss = 0.5 * ((ref.critic(obs) - ret) ** 2).mean()
    bound_loss = (torch.relu(mean - 1) ** 2 + torch.relu(-1 - mean) ** 2).sum(-1).mean()
    entropy = (0.5 + 0.5 * math.log(2 * math.pi) + ref.actor.log_std).sum() * torch.ones(())
    loss = policy_loss + c.value_coef * value_loss + c.action_bound_coef * bound_loss - c.entropy_coef * entropy
    params = [*ref.actor.parameters(), *ref.critic.parameters()]
    ref.optimizer.zero_grad()
    loss.backward()
    norm = torch.sqrt(sum((p.grad**2).sum() for p in params))
    with torch.no_grad():
        for p in params:  # SGD, the gradient scaled down to max_grad_norm where it is longer
            p -= c.learning_rate * p.grad * min(1.0, c.max_grad_norm / (float(norm) + 1e-6))
    losses = {"policy_loss": policy_loss.item(), "value_loss": value_loss.item(), "bound_loss": bound_loss.item(),
              "entropy": entropy.item(), "approx_kl": ((ratio - 1) - log_ratio).mean().item(),
              "clip_fraction": ((ratio - 1).abs() > eps).float().mean().item(), "learning_rate": c.learning_rate}
    return losses, [p.detach().clone() for p in params]


def test_one_ppo_update_is_the_clipped_surrogate_value_bound_and_entropy_step():
    ppo = make_ppo()
    rollout = make_rollout(ppo)
    expected, params = expected_ppo_step(ppo, rollout)
    assert 0 < expected["clip_fraction"] < 1 and expected["bound_loss"] > 0  # every term is in play
    got = ppo.update(rollout)
    assert got == pytest.approx(expected, rel=1e-5, abs=1e-7)
    for p, q in zip([*ppo.actor.parameters(), *ppo.critic.parameters()], params):
        torch.testing.assert_close(p, q, rtol=1e-5, atol=1e-6)
    # the normaliser took in the rollout's raw observations
    assert ppo.obs_normalizer.count == T * N
    np.testing.assert_allclose(ppo.obs_normalizer.mean, rollout.raw_obs.reshape(-1, OBS).mean(0), rtol=1e-12)


def test_ppo_update_runs_every_epoch_and_minibatch_and_stops_the_normaliser_when_full():
    ppo = make_ppo(epochs=3, minibatch_size=5, normalizer_max_samples=12)
    ppo.optimizer = torch.optim.Adam([*ppo.actor.parameters(), *ppo.critic.parameters()], lr=1e-2)
    rollout = make_rollout(ppo)
    before = ppo.optimizer.state_dict()
    ppo.update(rollout)
    assert ppo.optimizer.state_dict()["state"][0]["step"] == 3 * 3  # 12 samples in minibatches of 5: 3 per epoch
    assert before["state"] == {}
    ppo.update(rollout)
    assert ppo.obs_normalizer.count == 12  # frozen once it has normalizer_max_samples


def test_the_gradient_is_clipped_to_max_grad_norm():
    ppo = make_ppo(max_grad_norm=0.01)
    before = [p.detach().clone() for p in [*ppo.actor.parameters(), *ppo.critic.parameters()]]
    ppo.update(make_rollout(ppo))
    after = [*ppo.actor.parameters(), *ppo.critic.parameters()]
    moved = torch.sqrt(sum(((a - b) ** 2).sum() for a, b in zip(after, before)))
    assert float(moved.detach()) == pytest.approx(1e-2 * 0.01, rel=1e-3)  # lr x the clipped norm


def test_the_learning_rate_adapts_to_the_kl_within_its_bounds():
    ppo = make_ppo(desired_kl=0.01)
    lr = lambda: ppo.optimizer.param_groups[0]["lr"]  # noqa: E731
    ppo._adapt_learning_rate(0.03)
    assert lr() == pytest.approx(1e-2 / 1.5)
    ppo._adapt_learning_rate(0.004)
    assert lr() == pytest.approx(1e-2)
    ppo._adapt_learning_rate(0.001)
    assert lr() == pytest.approx(1e-2)  # capped at 1e-2
    ppo._adapt_learning_rate(0.02)  # exactly 2x: kept
    ppo._adapt_learning_rate(0.005)  # exactly 0.5x: kept
    assert lr() == pytest.approx(1e-2)
    for _ in range(40):
        ppo._adapt_learning_rate(1.0)
    assert lr() == pytest.approx(1e-6)  # floored at 1e-6
    rollout = make_rollout(ppo)
    assert ppo.update(rollout)["learning_rate"] == lr()


def test_a_critic_step_of_its_own_stays_fixed_while_the_actors_adapts():
    """ppo.critic_learning_rate: the critic trains at its own fixed step in its own Adam group; the adaptive
    step (desired_kl) shrinks and grows the actor's alone. Without it, one group holds both (as before)."""
    torch.manual_seed(0)
    shared = PPO(OBS, ACT, PPOConfig(actor_hidden=[8], critic_hidden=[8], desired_kl=0.01))
    assert len(shared.optimizer.param_groups) == 1
    ppo = PPO(OBS, ACT, PPOConfig(actor_hidden=[8], critic_hidden=[8], learning_rate=3e-5, desired_kl=0.01,
                                  critic_learning_rate=3e-4))
    actor_group, critic_group = ppo.optimizer.param_groups
    assert {id(p) for p in actor_group["params"]} == {id(p) for p in ppo.actor.parameters()}
    assert {id(p) for p in critic_group["params"]} == {id(p) for p in ppo.critic.parameters()}
    for _ in range(5):
        ppo._adapt_learning_rate(1.0)  # far over the target: the actor's step shrinks
    assert actor_group["lr"] == pytest.approx(3e-5 / 1.5**5) and critic_group["lr"] == 3e-4
    for _ in range(20):
        ppo._adapt_learning_rate(0.0)
    assert actor_group["lr"] == pytest.approx(1e-2) and critic_group["lr"] == 3e-4
    # the update steps both groups, each at its own rate, and reports the actor's
    critic0 = [p.detach().clone() for p in ppo.critic.parameters()]
    assert ppo.update(make_rollout(ppo))["learning_rate"] == actor_group["lr"]
    assert any(not torch.equal(a, b) for a, b in zip(ppo.critic.parameters(), critic0))


def test_acting_samples_around_the_mean_and_deterministic_acting_is_the_mean():
    ppo = make_ppo()
    raw = np.random.default_rng(0).normal(size=(5, OBS))
    actions, logp, values, obs = ppo.act(raw, deterministic=True)
    torch.testing.assert_close(actions, ppo.actor(obs))
    torch.testing.assert_close(logp, gaussian_logp(actions, ppo.actor(obs), ppo.actor.log_std))
    torch.testing.assert_close(values, ppo.critic(obs))
    torch.testing.assert_close(ppo.value(raw), values)
    torch.testing.assert_close(obs, torch.as_tensor(ppo.obs_normalizer.normalize(raw)))
    torch.manual_seed(3)
    sampled, _, _, _ = ppo.act(np.repeat(raw[:1], 4000, axis=0))
    assert sampled.std(0).numpy() == pytest.approx([0.5, 0.5], rel=0.05)
    ppo.update_normalizer(raw)
    assert ppo.obs_normalizer.count == 5


def test_final_observations_take_the_ended_episodes_last_observation():
    next_obs = np.zeros((3, 2))
    done = np.array([False, True, True])
    stored = np.empty(3, dtype=object)
    stored[1], stored[2] = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    got = final_observations(next_obs, {"final_obs": stored, "_final_obs": np.array([False, True, False])}, done)
    np.testing.assert_array_equal(got, [[0, 0], [1, 2], [0, 0]])  # the mask says which rows hold one
    dense = final_observations(next_obs, {"final_obs": np.arange(6.0).reshape(3, 2)}, done)
    np.testing.assert_array_equal(dense, [[0, 0], [2, 3], [4, 5]])
    np.testing.assert_array_equal(final_observations(next_obs, {}, done), next_obs)
    np.testing.assert_array_equal(final_observations(next_obs, {"final_obs": stored}, np.zeros(3, bool)), next_obs)
    assert final_observations(next_obs.astype(np.float32), {}, done).dtype == np.float64


def test_ppo_state_round_trips():
    ppo = PPO(OBS, ACT, PPOConfig(actor_hidden=[8], critic_hidden=[8], minibatch_size=6))
    ppo.update(make_rollout(ppo))
    other = PPO(OBS, ACT, PPOConfig(actor_hidden=[8], critic_hidden=[8], minibatch_size=6))
    other.load_state_dict(copy.deepcopy(ppo.state_dict()))
    raw = np.ones((2, OBS))
    for a, b in zip(ppo.act(raw, deterministic=True), other.act(raw, deterministic=True)):
        torch.testing.assert_close(a, b)
    assert other.optimizer.state_dict()["state"][0]["step"] == ppo.optimizer.state_dict()["state"][0]["step"]


class Reference:
    """Reference 'motion' features: 2-D points around (0.6, -0.4)."""

    def sample(self, n, rng):
        return (np.array([0.6, -0.4]) + 0.05 * rng.normal(size=(n, 2))).astype(np.float32)


def make_amp(**changes):
    torch.manual_seed(0)
    config = AMPConfig(**{**dict(hidden=[8], batch_size=6, steps_per_iteration=1, replay_size=10, replay_fraction=0.5,
                                 learning_rate=1e-2, gradient_penalty=10.0, logit_weight_decay=0.01), **changes})
    amp = AMP(2, config)
    amp.optimizer = sgd(amp.discriminator.parameters(), config.learning_rate)
    return amp


def check_one_discriminator_step(amp):
    """Compare ``amp.update`` (SGD, one step) with the formulas; returns the expected statistics."""
    policy = np.random.default_rng(5).normal(size=(8, 2)).astype(np.float32)
    ref_model = copy.deepcopy(amp)
    # replay the update's draws: the normaliser's reference batch, then one step's reference and policy batches
    rng = np.random.default_rng(9)
    ref_model.normalizer.update(np.concatenate([policy, Reference().sample(8, rng)]))
    ref_model.replay.add(policy)
    ref = torch.as_tensor(ref_model.normalizer.normalize(Reference().sample(6, rng))).requires_grad_(True)
    fresh = policy[rng.integers(8, size=3)]
    pol = torch.as_tensor(ref_model.normalizer.normalize(np.concatenate([fresh, ref_model.replay.sample(3, rng)])))
    d_ref, d_pol = ref_model.logits(ref), ref_model.logits(pol)
    lsgan = 0.5 * (((d_ref - 1) ** 2).mean() + ((d_pol + 1) ** 2).mean())
    grad, = torch.autograd.grad(d_ref.sum(), ref, create_graph=True)
    penalty = (grad**2).sum(-1).mean()
    decay = (ref_model.discriminator[-1].weight ** 2).sum()
    loss = lsgan + 0.5 * 10.0 * penalty + 0.01 * decay
    ref_model.optimizer.zero_grad()
    loss.backward()
    with torch.no_grad():
        for p in ref_model.discriminator.parameters():
            p -= 1e-2 * p.grad
    expected = {"disc_loss": lsgan.item(), "disc_grad_penalty": penalty.item(), "disc_reference": d_ref.mean().item(),
                "disc_policy": d_pol.mean().item(),
                "disc_accuracy": 0.5 * ((d_ref > 0).float().mean() + (d_pol < 0).float().mean()).item()}
    got = amp.update(policy, Reference(), np.random.default_rng(9))
    assert got == pytest.approx(expected, rel=1e-5, abs=1e-7)
    for p, q in zip(amp.discriminator.parameters(), ref_model.discriminator.parameters()):
        torch.testing.assert_close(p, q, rtol=1e-5, atol=1e-6)
    assert amp.replay.count == 8 and amp.normalizer.count == 16
    return expected


def test_one_discriminator_step_is_the_lsgan_loss_with_gradient_penalty_and_logit_decay():
    amp = make_amp()
    assert check_one_discriminator_step(amp)["disc_grad_penalty"] > 0
    # the style reward is the formula on the (normalised) features
    feats = Reference().sample(4, np.random.default_rng(2))
    d = amp.logits(torch.as_tensor(amp.normalizer.normalize(feats))).detach()
    assert d.shape == (4,)
    np.testing.assert_allclose(amp.style_reward(feats), torch.clamp(1 - 0.25 * (d - 1) ** 2, min=0).numpy(), rtol=1e-6)


def test_the_accuracy_counts_reference_above_zero_and_policy_below():
    """A linear discriminator that already separates the two: its accuracy is far from a coin's 0.5."""
    amp = make_amp(hidden=[])
    with torch.no_grad():
        amp.discriminator[-1].weight.copy_(torch.tensor([[1.0, -1.0]]))
        amp.discriminator[-1].bias.zero_()
    expected = check_one_discriminator_step(amp)
    assert expected["disc_accuracy"] > 0.6


def test_the_discriminator_is_built_from_its_config():
    amp = AMP(3, AMPConfig(hidden=[4], activation="tanh", learning_rate=3e-3, obs_clip=2.0))
    assert isinstance(amp.discriminator[1], torch.nn.Tanh) and amp.discriminator[-1].out_features == 1
    assert isinstance(AMP(3, AMPConfig(hidden=[4])).discriminator[1], torch.nn.ReLU)  # the default: relu
    assert amp.optimizer.param_groups[0]["lr"] == 3e-3 and amp.normalizer.clip == 2.0


def test_noisy_updates_draw_their_noise_from_the_given_generator():
    amp = make_amp(input_noise=0.1)
    policy = np.random.default_rng(5).normal(size=(8, 2)).astype(np.float32)
    stats = amp.update(policy, Reference(), np.random.default_rng(3))
    again = make_amp(input_noise=0.1)
    assert again.update(policy, Reference(), np.random.default_rng(3)) == stats  # the generator's draws only
    x = np.zeros((3, 2), np.float32)
    np.testing.assert_allclose(amp._noisy(x, np.random.default_rng(0)),
                               np.random.default_rng(0).standard_normal((3, 2)) * 0.1, rtol=1e-6)


def test_the_replay_buffer_is_a_ring_in_order():
    from deixis.rl.amp import ReplayBuffer

    buf = ReplayBuffer(5, 1)
    buf.add(np.array([[0.0], [1.0], [2.0]]))
    assert (buf.next, buf.count) == (3, 3)
    buf.add(np.array([[3.0], [4.0], [5.0], [6.0]]))
    np.testing.assert_array_equal(buf.data[:, 0], [5, 6, 2, 3, 4])
    assert (buf.next, buf.count) == (2, 5)


def test_amp_takes_its_steps_and_freezes_its_normaliser_when_full():
    amp = make_amp(steps_per_iteration=3, normalizer_max_samples=16)
    amp.optimizer = torch.optim.Adam(amp.discriminator.parameters(), lr=1e-2)
    policy = np.random.default_rng(5).normal(size=(8, 2)).astype(np.float32)
    amp.update(policy, Reference(), np.random.default_rng(1))
    assert amp.optimizer.state_dict()["state"][0]["step"] == 3
    amp.update(policy, Reference(), np.random.default_rng(2))
    assert amp.normalizer.count == 16 and amp.replay.count == 10  # the buffer keeps its capacity


def test_instance_noise_is_in_each_features_physical_unit():
    amp = AMP(2, AMPConfig(hidden=[4], input_noise=0.5), feature_scale=np.array([1.0, 0.01]))
    np.testing.assert_allclose(amp.noise_sd, [0.5, 0.005])
    noisy = amp._noisy(np.zeros((20000, 2), np.float32), np.random.default_rng(0))
    assert noisy.dtype == np.float32
    np.testing.assert_allclose(noisy.std(0), [0.5, 0.005], rtol=0.03)
    quiet = AMP(2, AMPConfig(hidden=[4]))
    x = np.ones((3, 2), np.float32)
    assert quiet._noisy(x, np.random.default_rng(0)) is x
    with pytest.raises(ValueError, match=r"feature_scale has shape \(3,\), expected \(2,\)"):
        AMP(2, AMPConfig(hidden=[4]), feature_scale=np.ones(3))


def test_amp_state_round_trips():
    amp = AMP(2, AMPConfig(hidden=[8], batch_size=6, steps_per_iteration=1, replay_size=10))
    policy = np.random.default_rng(5).normal(size=(8, 2)).astype(np.float32)
    amp.update(policy, Reference(), np.random.default_rng(1))
    other = AMP(2, AMPConfig(hidden=[8], batch_size=6, steps_per_iteration=1, replay_size=10))
    other.load_state_dict(copy.deepcopy(amp.state_dict()))
    feats = Reference().sample(3, np.random.default_rng(0))
    np.testing.assert_array_equal(other.style_reward(feats), amp.style_reward(feats))
    np.testing.assert_array_equal(other.replay.data, amp.replay.data)
    assert (other.replay.next, other.replay.count) == (amp.replay.next, amp.replay.count)


class CountingEnv:
    """Two envs whose observation is the step count; env 0 is truncated after 2 steps, env 1 terminates after 3."""

    def __init__(self):
        self.t = np.zeros(2)

    def step(self, actions):
        self.t += 1
        truncated = np.array([self.t[0] >= 2, False])
        terminated = np.array([False, self.t[1] >= 3])
        final = self.t[:, None].copy()
        reward = self.t.copy()
        self.t[truncated | terminated] = 0  # same-step autoreset
        return self.t[:, None].copy(), reward, terminated, truncated, {"final_obs": final, "seen": actions.shape}


def test_a_rollout_bootstraps_from_where_each_episode_ended():
    torch.manual_seed(0)
    ppo = PPO(1, ACT, PPOConfig(actor_hidden=[4], critic_hidden=[4]))
    seen = []
    rollout, last = collect_rollout(CountingEnv(), ppo, np.zeros((2, 1)), 4,
                                    on_step=lambda info, r, term, trunc: seen.append((r.tolist(), term.tolist(),
                                                                                      trunc.tolist())))
    v = lambda x: ppo.value(np.array(x, float)[:, None])  # noqa: E731
    assert rollout.obs.shape == (4, 2, 1) and rollout.actions.shape == (4, 2, ACT) and rollout.num_samples == 8
    np.testing.assert_array_equal(rollout.raw_obs[:, :, 0], [[0, 0], [1, 1], [0, 2], [1, 0]])
    np.testing.assert_array_equal(rollout.rewards.numpy(), [[1, 1], [2, 2], [1, 3], [2, 1]])
    assert rollout.rewards.dtype == torch.float32  # the env's float64 rewards, as the networks' float32
    np.testing.assert_array_equal(rollout.dones.numpy(), [[False, False], [True, False], [False, True], [True, False]])
    expected = torch.stack([v([1, 1]), v([2, 2]), v([1, 0]), v([2, 1])])  # V(s') of the observation stepped into...
    expected[1, 0] = v([2, 0])[0]  # ... V(final obs) where env 0 was truncated ...
    expected[2, 1] = 0.0  # ... nothing after env 1 terminated
    torch.testing.assert_close(rollout.next_values, expected)
    torch.testing.assert_close(rollout.values, torch.stack([v([0, 0]), v([1, 1]), v([0, 2]), v([1, 0])]))
    _, logp, _, _ = ppo.act(np.zeros((2, 1)))
    assert rollout.logp.shape == (4, 2) and logp.shape == (2,)
    np.testing.assert_array_equal(last, [[0], [1]])
    assert seen[1] == ([2.0, 2.0], [False, False], [True, False]) and len(seen) == 4


def test_both_networks_use_the_configured_activation():
    ppo = PPO(OBS, ACT, PPOConfig(actor_hidden=[4], critic_hidden=[4], activation="tanh"))
    assert isinstance(ppo.actor.mean_net[1], torch.nn.Tanh) and isinstance(ppo.critic.net[1], torch.nn.Tanh)


def test_configs_are_recorded_as_plain_dicts():
    assert PPOConfig(gamma=0.9).to_dict() == {**PPOConfig().to_dict(), "gamma": 0.9}
    assert PPOConfig().to_dict()["actor_hidden"] == [512, 256]
    assert AMPConfig(input_noise=0.2).to_dict()["input_noise"] == 0.2
