"""Summary statistics of a list of values, the one rule every table and JSON file uses.

The sd is the sample standard deviation (ddof=1, as papers report); one value has sd 0.0, and ``n`` says how
many values there were (a table prints "—" for an sd of fewer than two). No values: mean, sd and the
quantiles are None.
"""

from __future__ import annotations

import numpy as np


def mean_sd(values) -> dict[str, float | int | None]:
    """``{"mean", "sd", "n"}`` of ``values``."""
    v = np.asarray(values, float)
    if len(v) == 0:
        return {"mean": None, "sd": None, "n": 0}
    return {"mean": float(v.mean()), "sd": float(v.std(ddof=1)) if len(v) > 1 else 0.0, "n": int(len(v))}


def robust_stats(values) -> dict[str, float | int | None]:
    """``mean_sd`` with the median and 90th percentile: ``{"mean", "sd", "median", "p90", "n"}``."""
    s = mean_sd(values)
    v = np.asarray(values, float)
    quantiles = (float(np.median(v)), float(np.percentile(v, 90))) if len(v) else (None, None)
    return {"mean": s["mean"], "sd": s["sd"], "median": quantiles[0], "p90": quantiles[1], "n": s["n"]}


__all__ = ["mean_sd", "robust_stats"]
