"""Adversarial Motion Priors: a discriminator that tells reference motion from the policy's, and the style
reward it gives the policy (Peng et al. 2021), compact and readable top to bottom.

Each iteration: the policy's discriminator samples (``amp_frames`` consecutive frames of pose features) go
into a replay buffer; the discriminator takes a few steps on the least-squares GAN loss (reference -> +1,
policy -> -1) plus a gradient penalty on the normalised reference inputs; the trainer adds the style reward
``max(0, 1 - 0.25 (D - 1)^2)`` to the policy's task reward with the experiment's weights (w_I, w_G).

Instance noise (``input_noise``): both sides' training samples get Gaussian noise of that size in each
feature's physical unit (``feature_scale``). Without it the discriminator separates even plain PD tracking of
the references (a near-perfect imitator) from them by small offsets, e.g. of a synthetic pelvis that never
moves: 95.5% on held-out clips, 74% with the amp-fr noise (``benchmarks/amp_discriminator_pd.py``), so the
style reward says little about the motion.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import ClassVar, Protocol

import numpy as np
import torch

from deixis.ranges import Range, at_least, fraction, non_negative, positive
from deixis.rl.networks import mlp
from deixis.rl.normalizer import RunningNormalizer


@dataclass
class AMPConfig:
    hidden: list[int] = field(default_factory=lambda: [1024, 512])
    activation: str = "relu"
    learning_rate: float = 1e-4
    gradient_penalty: float = 10.0      # w_gp, on reference samples
    logit_weight_decay: float = 0.01    # keeps the output layer small, so D stays informative
    batch_size: int = 512               # reference samples (and as many policy samples) per step
    steps_per_iteration: int = 8
    replay_size: int = 100_000
    replay_fraction: float = 0.5        # share of policy samples drawn from the replay buffer
    obs_clip: float = 5.0
    normalizer_max_samples: float = 2e6
    input_noise: float = 0.0            # instance noise sd, in units of each feature's physical scale

    # Valid values (deixis.ranges, checked by the experiment loader); hidden: a list of whole numbers >= 1.
    RANGES: ClassVar[dict[str, Range]] = {
        "learning_rate": positive(), "gradient_penalty": non_negative(), "logit_weight_decay": non_negative(),
        "batch_size": at_least(1), "steps_per_iteration": at_least(1), "replay_size": at_least(1),
        "replay_fraction": fraction(), "obs_clip": positive(), "normalizer_max_samples": non_negative(),
        "input_noise": non_negative(),
    }
    ACTIVATIONS: ClassVar[tuple[str, ...]] = ("elu", "relu", "tanh")

    def to_dict(self) -> dict:
        return asdict(self)


class ReferenceSampler(Protocol):
    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray: ...


def style_reward(d: torch.Tensor) -> torch.Tensor:
    """AMP's style reward from discriminator outputs: 1 at D = 1 (looks like reference), 0 at D <= -1."""
    return torch.clamp(1.0 - 0.25 * (d - 1.0) ** 2, min=0.0)


class ReplayBuffer:
    """A ring buffer of the most recent ``capacity`` policy samples."""

    def __init__(self, capacity: int, size: int):
        self.data = np.zeros((capacity, size), dtype=np.float32)
        self.capacity = capacity
        self.next = 0
        self.count = 0

    def add(self, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=np.float32)[-self.capacity:]
        idx = (self.next + np.arange(len(x))) % self.capacity
        self.data[idx] = x
        self.next = int((self.next + len(x)) % self.capacity)
        self.count = int(min(self.count + len(x), self.capacity))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.data[rng.integers(self.count, size=n)]

    def state_dict(self) -> dict:
        return {"data": self.data[: self.count].copy() if self.count < self.capacity else self.data.copy(),
                "next": self.next, "count": self.count}

    def load_state_dict(self, state: dict) -> None:
        self.data[: len(state["data"])] = state["data"]
        self.next, self.count = int(state["next"]), int(state["count"])


def with_instance_noise(features: np.ndarray, sd: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``features`` plus Gaussian instance noise of ``sd`` per feature, as float32: what the discriminator trains on."""
    return (features + rng.standard_normal(features.shape) * sd).astype(np.float32)


class AMP:
    """Discriminator, its input normaliser, optimiser and replay buffer."""

    def __init__(self, feature_size: int, config: AMPConfig, feature_scale: np.ndarray | None = None):
        self.config = c = config
        scale = np.ones(feature_size) if feature_scale is None else np.asarray(feature_scale, float)
        if scale.shape != (feature_size,):
            raise ValueError(f"feature_scale has shape {scale.shape}, expected ({feature_size},)")
        self.noise_sd = (c.input_noise * scale).astype(np.float32)
        self.discriminator = mlp(feature_size, c.hidden, 1, c.activation)
        self.normalizer = RunningNormalizer(feature_size, clip=c.obs_clip)
        self.optimizer = torch.optim.Adam(self.discriminator.parameters(), lr=c.learning_rate)
        self.replay = ReplayBuffer(c.replay_size, feature_size)

    def logits(self, features: torch.Tensor) -> torch.Tensor:
        """D on normalised features."""
        return self.discriminator(features).squeeze(-1)

    @torch.no_grad()
    def style_reward(self, features: np.ndarray) -> np.ndarray:
        d = self.logits(torch.as_tensor(self.normalizer.normalize(features)))
        return style_reward(d).numpy()

    def update(self, policy_features: np.ndarray, reference: ReferenceSampler, rng: np.random.Generator) -> dict:
        """Store the rollout's policy samples, then take ``steps_per_iteration`` discriminator steps."""
        c = self.config
        policy_features = np.asarray(policy_features, dtype=np.float32)
        if self.normalizer.count < c.normalizer_max_samples:
            self.normalizer.update(np.concatenate([policy_features, reference.sample(len(policy_features), rng)]))
        self.replay.add(policy_features)

        stats: dict[str, list[float]] = {k: [] for k in ("disc_loss", "disc_grad_penalty", "disc_reference",
                                                          "disc_policy", "disc_accuracy")}
        n_replay = int(round(c.batch_size * c.replay_fraction))
        for _ in range(c.steps_per_iteration):
            # A batch: reference samples, and policy samples half fresh, half from the replay buffer.
            ref = self._noisy(reference.sample(c.batch_size, rng), rng)
            fresh = policy_features[rng.integers(len(policy_features), size=c.batch_size - n_replay)]
            pol = self._noisy(np.concatenate([fresh, self.replay.sample(n_replay, rng)]), rng)
            ref = torch.as_tensor(self.normalizer.normalize(ref))
            pol = torch.as_tensor(self.normalizer.normalize(pol))
            ref.requires_grad_(True)

            # Least-squares GAN: reference -> +1, policy -> -1.
            d_ref, d_pol = self.logits(ref), self.logits(pol)
            lsgan = 0.5 * ((d_ref - 1).pow(2).mean() + (d_pol + 1).pow(2).mean())
            # Gradient penalty on the reference inputs smooths D where the policy should go.
            grad, = torch.autograd.grad(d_ref.sum(), ref, create_graph=True)
            penalty = grad.pow(2).sum(-1).mean()
            logit_decay = self.discriminator[-1].weight.pow(2).sum()
            loss = lsgan + 0.5 * c.gradient_penalty * penalty + c.logit_weight_decay * logit_decay

            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()

            with torch.no_grad():
                stats["disc_loss"].append(lsgan.item())
                stats["disc_grad_penalty"].append(penalty.item())
                stats["disc_reference"].append(d_ref.mean().item())
                stats["disc_policy"].append(d_pol.mean().item())
                stats["disc_accuracy"].append(0.5 * ((d_ref > 0).float().mean() + (d_pol < 0).float().mean()).item())
        return {k: float(np.mean(v)) for k, v in stats.items()}

    def _noisy(self, features: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if not self.config.input_noise:
            return features
        return with_instance_noise(features, self.noise_sd, rng)

    def state_dict(self) -> dict:
        return {"discriminator": self.discriminator.state_dict(), "optimizer": self.optimizer.state_dict(),
                "normalizer": self.normalizer.state_dict(), "replay": self.replay.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.discriminator.load_state_dict(state["discriminator"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.normalizer.load_state_dict(state["normalizer"])
        self.replay.load_state_dict(state["replay"])
