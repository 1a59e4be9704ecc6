"""Proximal Policy Optimisation, compact and readable top to bottom (in the manner of CleanRL).

One iteration is: collect ``steps`` transitions from every env of a vector env (``collect_rollout``), turn
the rewards into advantages with GAE (``compute_gae``), then take a few epochs of minibatch steps on the
clipped surrogate objective plus a value loss and a penalty on mean actions beyond [-1, 1] (``PPO.update``).

Episode ends are handled the way time limits need: a *terminated* step (the character fell) has no future
value; a *truncated* step (the clip ended) bootstraps from the value of the final observation, which the
vector env reports in ``info["final_obs"]`` while it already returns the reset observation.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Callable, ClassVar

import numpy as np
import torch

from deixis.ranges import Range, at_least, discount, non_negative, positive
from deixis.rl.networks import Actor, Critic
from deixis.rl.normalizer import RunningNormalizer

if TYPE_CHECKING:  # the annotation only; at run time the trainer hands the mirror in
    from deixis.rl.policy import HandMirror


@dataclass
class PPOConfig:
    actor_hidden: list[int] = field(default_factory=lambda: [512, 256])
    critic_hidden: list[int] = field(default_factory=lambda: [512, 256])
    activation: str = "elu"
    init_std: float = 0.05          # action std in normalised units
    learn_std: bool = False
    learning_rate: float = 3e-4
    desired_kl: float | None = None  # if set, adapt the learning rate so each minibatch step moves ~ this KL
    # The critic's own fixed step; None = the actor's (one step for both, adapted together with desired_kl).
    # A small adapted actor step otherwise starves the value regression (D51).
    critic_learning_rate: float | None = None
    gamma: float = 0.95
    gae_lambda: float = 0.95
    clip_ratio: float = 0.2
    epochs: int = 5
    minibatch_size: int = 512
    value_coef: float = 0.5
    entropy_coef: float = 0.0
    action_bound_coef: float = 10.0   # penalty on mean actions outside [-1, 1]
    max_grad_norm: float = 1.0
    reward_scale: float = 1.0
    normalize_advantages: bool = True
    obs_clip: float = 5.0
    normalizer_max_samples: float = 5e6  # freeze observation statistics after this many samples

    # Valid values (deixis.ranges, checked by the experiment loader); layer sizes: lists of whole numbers >= 1.
    RANGES: ClassVar[dict[str, Range]] = {
        "init_std": positive(), "learning_rate": positive(), "desired_kl": positive(optional=True),
        "critic_learning_rate": positive(optional=True),
        "gamma": discount(), "gae_lambda": discount(), "clip_ratio": positive(), "epochs": at_least(1),
        "minibatch_size": at_least(1), "value_coef": non_negative(), "entropy_coef": non_negative(),
        "action_bound_coef": non_negative(), "max_grad_norm": positive(), "reward_scale": positive(),
        "obs_clip": positive(), "normalizer_max_samples": non_negative(),
    }
    ACTIVATIONS: ClassVar[tuple[str, ...]] = ("elu", "relu", "tanh")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class RolloutBuffer:
    """PPO's buffer of ``steps`` x ``num_envs`` transitions, collected for one update. ``obs`` are already
    normalised (with the statistics of the time). Not ``evaluation.protocol.Rollout``, a recorded trajectory."""

    obs: torch.Tensor          # (T, N, obs)
    actions: torch.Tensor      # (T, N, act)
    logp: torch.Tensor         # (T, N)
    values: torch.Tensor       # (T, N)
    rewards: torch.Tensor      # (T, N)
    next_values: torch.Tensor  # (T, N): V(s') for the bootstrap; 0 after a termination
    dones: torch.Tensor        # (T, N): episode ended after this step (terminated or truncated)
    raw_obs: np.ndarray        # (T, N, obs) unnormalised, for the normaliser update

    @property
    def num_samples(self) -> int:
        return int(self.rewards.numel())


def compute_gae(rewards: torch.Tensor, values: torch.Tensor, next_values: torch.Tensor, dones: torch.Tensor,
                gamma: float, lam: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimation over (T, N) arrays. Returns (advantages, value targets)."""
    deltas = rewards + gamma * next_values - values
    advantages = torch.zeros_like(rewards)
    running = torch.zeros_like(rewards[0])
    for t in reversed(range(len(rewards))):
        running = deltas[t] + gamma * lam * (~dones[t]) * running
        advantages[t] = running
    return advantages, advantages + values


def final_observations(next_obs: np.ndarray, info: dict, done: np.ndarray) -> np.ndarray:
    """The observation each env ended its step in: ``info["final_obs"]`` where an episode ended, else ``next_obs``.

    Accepts both gymnasium's same-step autoreset layout (an object array with a ``_final_obs`` mask) and a
    dense (N, obs) array.
    """
    final = np.array(next_obs, dtype=np.float64, copy=True)
    if not done.any() or "final_obs" not in info:
        return final
    stored = info["final_obs"]
    mask = np.asarray(info.get("_final_obs", done), dtype=bool)
    for i in np.flatnonzero(mask):
        final[i] = np.asarray(stored[i], dtype=np.float64)
    return final


class PPO:
    """Actor, critic, observation normaliser and their optimiser."""

    def __init__(self, obs_size: int, act_size: int, config: PPOConfig):
        self.config = c = config
        self.actor = Actor(obs_size, act_size, c.actor_hidden, c.activation, c.init_std, c.learn_std)
        self.critic = Critic(obs_size, c.critic_hidden, c.activation)
        self.obs_normalizer = RunningNormalizer(obs_size, clip=c.obs_clip)
        if c.critic_learning_rate is None:  # one group: the actor's step, adapted, is the critic's
            groups = [{"params": [*self.actor.parameters(), *self.critic.parameters()]}]
        else:  # the actor's group first: it is the one the adaptive step changes and the logs report
            groups = [{"params": list(self.actor.parameters())},
                      {"params": list(self.critic.parameters()), "lr": c.critic_learning_rate, "fixed": True}]
        self.optimizer = torch.optim.Adam(groups, lr=c.learning_rate)

    # ----- acting -------------------------------------------------------------------------------
    @torch.no_grad()
    def act(self, raw_obs: np.ndarray, deterministic: bool = False):
        """(actions, log-probabilities, values, normalised obs) for a batch of raw observations."""
        obs = torch.as_tensor(self.obs_normalizer.normalize(raw_obs))
        dist = self.actor.distribution(obs)
        actions = dist.mean if deterministic else dist.sample()
        return actions, dist.log_prob(actions).sum(-1), self.critic(obs), obs

    @torch.no_grad()
    def value(self, raw_obs: np.ndarray) -> torch.Tensor:
        return self.critic(torch.as_tensor(self.obs_normalizer.normalize(raw_obs)))

    def update_normalizer(self, raw_obs: np.ndarray) -> None:
        if self.obs_normalizer.count < self.config.normalizer_max_samples:
            self.obs_normalizer.update(raw_obs)

    # ----- learning -----------------------------------------------------------------------------
    def update(self, rollout: RolloutBuffer, actor_frozen: bool = False) -> dict[str, float]:
        """A few epochs of clipped-surrogate minibatch steps on one rollout. Returns mean losses. With
        ``actor_frozen`` only the value regression is stepped (the actor gets no gradient, the adaptive step
        is left alone): a critic's warm-up."""
        c = self.config
        rewards = rollout.rewards * c.reward_scale
        advantages, returns = compute_gae(rewards, rollout.values, rollout.next_values, rollout.dones,
                                          c.gamma, c.gae_lambda)
        obs = rollout.obs.flatten(0, 1)
        actions = rollout.actions.flatten(0, 1)
        old_logp = rollout.logp.flatten()
        advantages, returns = advantages.flatten(), returns.flatten()
        if c.normalize_advantages:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

        stats: dict[str, list[float]] = {k: [] for k in ("policy_loss", "value_loss", "bound_loss", "entropy",
                                                          "approx_kl", "clip_fraction")}
        n = len(obs)
        for _ in range(c.epochs):
            for idx in torch.randperm(n).split(c.minibatch_size):
                dist = self.actor.distribution(obs[idx])
                logp = dist.log_prob(actions[idx]).sum(-1)
                log_ratio = logp - old_logp[idx]
                ratio = log_ratio.exp()

                # Clipped surrogate objective.
                adv = advantages[idx]
                policy_loss = -torch.min(ratio * adv, ratio.clamp(1 - c.clip_ratio, 1 + c.clip_ratio) * adv).mean()
                # Value regression onto the GAE returns.
                value_loss = 0.5 * (self.critic(obs[idx]) - returns[idx]).pow(2).mean()
                # Keep mean actions inside the normalised bounds: outside them the PD targets saturate.
                mean = dist.mean
                bound_loss = (mean - mean.clamp(-1.0, 1.0)).pow(2).sum(-1).mean()
                entropy = dist.entropy().sum(-1).mean()

                if actor_frozen:
                    loss = c.value_coef * value_loss
                else:
                    loss = (policy_loss + c.value_coef * value_loss + c.action_bound_coef * bound_loss
                            - c.entropy_coef * entropy)
                self.optimizer.zero_grad(set_to_none=True)  # a frozen actor's grads stay None: Adam skips it
                loss.backward()
                torch.nn.utils.clip_grad_norm_([*self.actor.parameters(), *self.critic.parameters()], c.max_grad_norm)
                self.optimizer.step()
                kl = ((ratio - 1) - log_ratio).mean().item()
                if c.desired_kl is not None and not actor_frozen:
                    self._adapt_learning_rate(kl)

                with torch.no_grad():
                    stats["policy_loss"].append(policy_loss.item())
                    stats["value_loss"].append(value_loss.item())
                    stats["bound_loss"].append(bound_loss.item())
                    stats["entropy"].append(entropy.item())
                    stats["approx_kl"].append(kl)
                    stats["clip_fraction"].append(((ratio - 1).abs() > c.clip_ratio).float().mean().item())
        self.update_normalizer(rollout.raw_obs)
        out = {k: float(np.mean(v)) for k, v in stats.items()}
        out["learning_rate"] = self.optimizer.param_groups[0]["lr"]
        return out

    def _adapt_learning_rate(self, kl: float) -> None:
        """Shrink the step when the policy moved too far, grow it when it hardly moved (factor 1.5)."""
        target = self.config.desired_kl
        for group in self.optimizer.param_groups:
            if group.get("fixed"):
                continue
            if kl > 2.0 * target:
                group["lr"] = max(group["lr"] / 1.5, 1e-6)
            elif kl < 0.5 * target:
                group["lr"] = min(group["lr"] * 1.5, 1e-2)

    # ----- saving -------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
                "optimizer": self.optimizer.state_dict(), "obs_normalizer": self.obs_normalizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.obs_normalizer.load_state_dict(state["obs_normalizer"])


StepHook = Callable[[dict, np.ndarray, np.ndarray, np.ndarray], None]


def collect_rollout(env, ppo: PPO, obs: np.ndarray, steps: int, on_step: StepHook | None = None,
                    mirror: HandMirror | None = None):
    """Run ``steps`` steps of every env with the current policy. Returns (rollout, the next observation).

    ``on_step(info, reward, terminated, truncated)`` sees every step's info (reward terms, AMP features).
    The env must reset finished episodes within the same step and report ``info["final_obs"]``.
    ``mirror`` (a ``rl.policy.HandMirror``, ``train.mirror_hand``): its hand's rows are seen, acted on and
    stored as the mirror image of the other hand's, and their actions reflected back for the env, so the actor
    and critic learn one hand from both hands' episodes.
    """
    def seen(raw: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(what the actor sees, which rows were reflected) of raw observations."""
        if mirror is None:
            return raw, None
        rows = mirror.rows(raw)
        return mirror.observations(raw, rows), rows

    buf: dict[str, list] = {k: [] for k in ("obs", "raw_obs", "actions", "logp", "values", "rewards",
                                            "next_values", "dones")}
    ended_values = []  # per step: V(final obs) where an episode was truncated, 0 where it terminated
    raw = obs
    obs, reflected = seen(raw)
    for _ in range(steps):
        actions, logp, values, normed = ppo.act(obs)
        env_actions = actions.numpy() if reflected is None else mirror.actions(actions.numpy(), reflected)
        raw, reward, terminated, truncated, info = env.step(env_actions)
        next_obs, next_reflected = seen(raw)
        terminated, truncated = np.asarray(terminated, bool), np.asarray(truncated, bool)
        done = terminated | truncated
        # Bootstrap from where each episode actually ended; nothing after a fall.
        ended = torch.zeros(len(done))
        if truncated.any():
            ended = ppo.value(seen(final_observations(raw, info, done))[0])
        ended[torch.as_tensor(terminated)] = 0.0
        if on_step is not None:
            on_step(info, np.asarray(reward), terminated, truncated)
        buf["obs"].append(normed)
        buf["raw_obs"].append(np.asarray(obs))
        buf["actions"].append(actions)
        buf["logp"].append(logp)
        buf["values"].append(values)
        buf["rewards"].append(torch.as_tensor(np.asarray(reward), dtype=torch.float32))
        buf["dones"].append(torch.as_tensor(done))
        ended_values.append(ended)
        obs, reflected = next_obs, next_reflected
    # Where an episode goes on, V(s') is the value the next step computed anyway.
    following = torch.stack([*buf["values"][1:], ppo.value(obs)])
    dones = torch.stack(buf["dones"])
    buf["next_values"] = list(torch.where(dones, torch.stack(ended_values), following))
    rollout = RolloutBuffer(raw_obs=np.stack(buf.pop("raw_obs")), **{k: torch.stack(v) for k, v in buf.items()})
    return rollout, raw
