"""Time profiles of a movement: the minimum-jerk position profile (Flash & Hogan 1985), which the synthetic
generator's strokes, the demo clips and the tempo term's schedule all follow."""

from __future__ import annotations

import numpy as np


def minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """The minimum-jerk position profile 10 t^3 - 15 t^4 + 6 t^5 of the clock ``tau`` (clipped to [0, 1]): 0 to 1
    with zero speed and acceleration at both ends, the speed peaking at half the movement."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)


__all__ = ["minimum_jerk"]
