"""The paper's Table II, and drawing per-movement kinematic targets that reproduce it.

For each hand the targets (rise time, mean speed over the rise, peak speed, duration) are drawn from a
Gaussian copula with log-normal marginals and then shifted and scaled so that the group's sample mean and
standard deviation equal the table's; seeds change individual movements, not the statistics.
The tuples are matched to movements by rank: the longest hand paths get the largest
rise time x mean speed products. They are then adjusted, as little as possible, to what the humanoid can
do: its hand travels about 0.7 m from rest to a pointing pose, while Table II's rise time x mean speed is
about 0.65 m on average (the recorded rises were shorter), so not every moment can be met at once; a small
constrained least-squares fit (SLSQP) spreads the unavoidable error over the table's means and sds.
"""

from __future__ import annotations

import numpy as np

from deixis.paper import TABLE_II as PAPER_TABLE_II
from deixis.synth.kinematics import Desired

#: Table II (mean, sd) per hand: duration (s), rise time (s), peak speed (m/s), mean speed over the rise (m/s).
TABLE_II = PAPER_TABLE_II
FIELDS = ("rise_time", "mean_speed", "peak_speed", "duration")
#: Correlations of the copula, in FIELDS order. Slow rises tend to be long ones, fast strokes peak
#: higher, long holds come with long rises. (The rise-speed link keeps rise x speed close to the narrow
#: spread of the humanoid's path lengths.)
CORRELATION = np.array([
    [1.0, -0.3, -0.2, 0.4],
    [-0.3, 1.0, 0.55, 0.0],
    [-0.2, 0.55, 1.0, 0.0],
    [0.4, 0.0, 0.0, 1.0],
])
#: Feasibility of a movement on the humanoid: its rise path may be bent at most this much longer than the
#: shortest; a stroke's peak is at least this multiple of its mean speed (cruise limit); the retraction
#: is at most this much slower than its fastest; the hold lasts at least this long (s).
MAX_BENT = 1.5
MIN_PEAK_RATIO = 1.55
MAX_RETRACT_SLOWDOWN = 1.1
MIN_HOLD_S = 0.45
#: A hover (the rise's time beyond its main stroke) lasts at most this long (s); a main stroke's peak is
#: about this multiple of its length over its duration (minimum jerk along the humanoid's paths).
MAX_HOVER_S = 0.55
STROKE_PEAK = 1.93
#: The fit: relative deviation scales of the soft minimax term (one fit each), and the iteration budget.
SPREADS = (0.05, 0.08)
MAX_ITER = 100
LOG_LIMIT = 5.0  # |log value| bound for numerical safety (e^5 ~ 150 s or m/s)
#: Lower bounds that keep every drawn movement physically sensible.
FLOORS = {"rise_time": 0.25, "mean_speed": 0.25, "peak_speed": 0.7, "duration": 0.9}


def draw_table(rng: np.random.Generator, n: int, hand: str) -> dict[str, np.ndarray]:
    """n values per field whose sample mean and sd (ddof=1) are Table II's for ``hand``."""
    stats = TABLE_II[hand]
    z = rng.multivariate_normal(np.zeros(len(FIELDS)), CORRELATION, size=n)
    out = {}
    for k, name in enumerate(FIELDS):
        mean, sd = stats[name]
        x = np.exp((sd / mean) * z[:, k])  # log-normal shape with the table's coefficient of variation
        x = mean + sd * (x - x.mean()) / x.std(ddof=1)
        out[name] = np.maximum(x, FLOORS[name])
    return out


def desired_for(rng: np.random.Generator, hand: str, path_lengths: np.ndarray,
                retract_unit_peaks: np.ndarray | None = None, fit: bool = True) -> list[Desired]:
    """Kinematic targets for movements of one hand that a humanoid with these hand paths can perform.

    ``path_lengths``: each movement's shortest rise path (m); ``retract_unit_peaks``: the peak speed of
    its retraction stroke if it lasted 1 s (m/s). The copula draw is matched to the movements by rank of
    path length, then adjusted as little as possible (in log space) so that every movement is feasible
    (rise time x mean speed >= path length, a peak that a smooth stroke can have, a hold of at least
    MIN_HOLD) while the group's means and sds stay as close as possible to Table II's. With ``fit`` False
    the draw is only repaired movement by movement (for tasks Table II does not describe).
    """
    from scipy.optimize import minimize

    n = len(path_lengths)
    lengths = np.asarray(path_lengths, float)
    ret = np.full(n, 1.9 * lengths.mean()) if retract_unit_peaks is None else np.asarray(retract_unit_peaks, float)
    drawn = draw_table(rng, n, hand)
    product_order = np.argsort(drawn["rise_time"] * drawn["mean_speed"])
    pick = np.empty(n, dtype=int)
    pick[np.argsort(lengths)] = product_order
    x0 = np.log(np.stack([drawn[f][pick] for f in FIELDS], axis=1))  # (n, 4) in FIELDS order
    want_mean = np.array([TABLE_II[hand][f][0] for f in FIELDS])
    want_sd = np.array([TABLE_II[hand][f][1] for f in FIELDS])

    lam = 1e-3

    spread = SPREADS[0]

    def deviations(v: np.ndarray) -> np.ndarray:
        return np.r_[v.mean(0) / want_mean - 1.0, v.std(0, ddof=1) / want_sd - 1.0]

    def objective(flat: np.ndarray) -> tuple[float, np.ndarray]:
        x = np.clip(flat.reshape(n, 4), -LOG_LIMIT, LOG_LIMIT)  # SLSQP's trial steps can be wild
        v = np.exp(x)
        mean, sd = v.mean(0), v.std(0, ddof=1)
        dev_m = np.clip(mean / want_mean - 1.0, -3.0, 3.0)
        dev_s = np.clip(sd / want_sd - 1.0, -3.0, 3.0)
        # Squares, plus a steep sixth power so that no single moment strays far (a soft minimax).
        value = float(np.sum(dev_m**2 + (dev_m / spread) ** 6) + np.sum(dev_s**2 + (dev_s / spread) ** 6)
                      + lam * np.mean((x - x0) ** 2))
        g_m = 2 * dev_m + 6 * dev_m**5 / spread**6
        g_s = 2 * dev_s + 6 * dev_s**5 / spread**6
        grad = (g_m / want_mean * v / n + g_s / want_sd * (v - mean) * v / ((n - 1) * sd)
                + 2 * lam * (x - x0) / x.size)
        return value, grad.ravel()

    eye = np.eye(n)
    zero = np.zeros((n, n))

    def feasibility(flat: np.ndarray) -> np.ndarray:
        a, b, c, d = np.clip(flat.reshape(n, 4), -LOG_LIMIT, LOG_LIMIT).T
        return np.r_[
            a + b - np.log(lengths),  # the path can be bent longer, never shorter
            np.log(MAX_BENT * lengths) - a - b,
            c - b - np.log(MIN_PEAK_RATIO),  # the flattest stroke peaks this much above its mean
            np.exp(d) - np.exp(a) - MAX_RETRACT_SLOWDOWN * ret * np.exp(-c) - MIN_HOLD_S,
            np.exp(a) - FLOORS["rise_time"],
            MAX_HOVER_S + STROKE_PEAK * lengths * np.exp(-c) - np.exp(a),  # rise - main stroke = the hover
        ]

    def feasibility_jac(flat: np.ndarray) -> np.ndarray:
        a, b, c, d = np.clip(flat.reshape(n, 4), -LOG_LIMIT, LOG_LIMIT).T
        rows = [
            [eye, eye, zero, zero],
            [-eye, -eye, zero, zero],
            [zero, -eye, eye, zero],
            [np.diag(-np.exp(a)), zero, np.diag(MAX_RETRACT_SLOWDOWN * ret * np.exp(-c)), np.diag(np.exp(d))],
            [np.diag(np.exp(a)), zero, zero, zero],
            [np.diag(-np.exp(a)), zero, np.diag(-STROKE_PEAK * lengths * np.exp(-c)), zero],
        ]
        # Variables are stored movement-major (a0 b0 c0 d0 a1 ...): interleave the field blocks.
        jac = np.block(rows)
        order = np.arange(4 * n).reshape(4, n).T.ravel()
        return jac[:, order]

    start = x0.copy()
    start[:, 0] = np.maximum(start[:, 0], np.log(lengths) - start[:, 1])  # a feasible-ish start
    if not fit:
        rise, speed, peak, dur = np.exp(start).T
        peak = np.maximum(peak, MIN_PEAK_RATIO * speed)
        dur = np.maximum(dur, rise + MAX_RETRACT_SLOWDOWN * ret / peak + MIN_HOLD_S)
        return [Desired(*map(float, row)) for row in zip(rise, speed, peak, dur)]
    # SLSQP can stop in a poor local optimum; fit with each spread and keep the one that strays least
    # from the table.
    best, best_dev = None, np.inf
    for spread in SPREADS:
        res = minimize(objective, start.ravel(), jac=True, method="SLSQP",
                       constraints=[{"type": "ineq", "fun": feasibility, "jac": feasibility_jac}],
                       options={"maxiter": MAX_ITER, "ftol": 1e-9})
        v = np.exp(np.clip(res.x.reshape(n, 4), -LOG_LIMIT, LOG_LIMIT))
        worst = float(np.max(np.abs(deviations(v))))
        if worst < best_dev:
            best, best_dev = v, worst
    v = best if best is not None else np.exp(start)
    return [Desired(*(float(v[i, k]) for k in range(4))) for i in range(n)]
