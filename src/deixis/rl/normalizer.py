"""Running mean / standard deviation of observations, for normalising network inputs.

Statistics are accumulated in float64 with the parallel (Chan et al.) update, so the order in which batches
arrive does not matter beyond rounding; normalised values are clipped to +-``clip`` standard deviations.
"""

from __future__ import annotations

import numpy as np


class RunningNormalizer:
    """Tracks mean and variance of vectors of size ``size``; ``normalize`` maps them to ~N(0, 1)."""

    def __init__(self, size: int, clip: float = 5.0, eps: float = 1e-4):
        self.size = size
        self.clip = clip
        self.eps = eps
        self.mean = np.zeros(size)
        self.var = np.ones(size)
        self.count = 0.0

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=np.float64).reshape(-1, self.size)
        if len(x) == 0:
            return
        batch_mean, batch_var, n = x.mean(axis=0), x.var(axis=0), float(len(x))
        total = self.count + n
        delta = batch_mean - self.mean
        self.mean = self.mean + delta * n / total
        self.var = (self.var * self.count + batch_var * n + delta**2 * self.count * n / total) / total
        self.count = total

    def normalize(self, x: np.ndarray) -> np.ndarray:
        std = np.sqrt(self.var + self.eps)
        return np.clip((np.asarray(x) - self.mean) / std, -self.clip, self.clip).astype(np.float32)

    def state_dict(self) -> dict:
        return {"mean": self.mean.copy(), "var": self.var.copy(), "count": self.count, "clip": self.clip, "eps": self.eps}

    def load_state_dict(self, state: dict) -> None:
        self.mean = np.array(state["mean"], dtype=np.float64)
        self.var = np.array(state["var"], dtype=np.float64)
        self.count = float(state["count"])
        self.clip = float(state["clip"])
        self.eps = float(state["eps"])
        self.size = len(self.mean)
