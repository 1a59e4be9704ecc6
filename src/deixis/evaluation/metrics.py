"""Per-episode metrics of a pointing-reward curve: precision (r_max, r_min, r_mean) and smoothness
(vel_r, acc_r, jerk_r: mean absolute first, second and third time derivatives at the control rate)."""

from __future__ import annotations

import numpy as np

from deixis.stats import mean_sd

PRECISION_KEYS = ("r_max", "r_min", "r_mean")
SMOOTHNESS_KEYS = ("vel_r", "acc_r", "jerk_r")
METRIC_KEYS = PRECISION_KEYS + SMOOTHNESS_KEYS


def curve_metrics(rewards: np.ndarray, dt: float) -> dict[str, float]:
    """Metrics of one reward curve sampled every ``dt`` seconds (finite differences, divided by dt^k)."""
    r = np.asarray(rewards, dtype=float)
    if r.ndim != 1 or len(r) < 4:
        raise ValueError(f"a reward curve needs at least 4 samples to take a third derivative, got shape {r.shape}")
    out = {"r_max": float(r.max()), "r_min": float(r.min()), "r_mean": float(r.mean())}
    for order, key in enumerate(SMOOTHNESS_KEYS, start=1):
        out[key] = float(np.mean(np.abs(np.diff(r, n=order))) / dt**order)
    return out


def summarize(per_episode: list[dict[str, float]], keys: tuple[str, ...] = METRIC_KEYS) -> dict[str, dict[str, float]]:
    """``deixis.stats.mean_sd`` of each metric over the episodes that have it."""
    values = {key: [ep[key] for ep in per_episode if key in ep] for key in keys}
    return {key: mean_sd(v) for key, v in values.items() if v}
