"""Per-movement metrics (paper section III): duration, rise time, peak hand speed over the movement, mean hand
speed over the rise, when the speed peaks within the rise, endpoint precision at the apex under both pointing
rules, and time-normalised profiles.

Speeds are the norm of the central-difference derivative (``np.gradient``) of the hand positions after the
segmentation's low-pass filter (2nd-order Butterworth, zero phase, 10 Hz by default), in mm/s. The mean
speed over the rise is the mean of the per-frame speeds from start to rise_end (path length / rise time).
The time to peak speed is a fraction of the rise: (t_peak - start) / (rise_end - start), with t_peak the fastest
frame of the rise refined by a parabola through it and its neighbours (a 30 Hz rollout's frames are 5-7 % of a
rise apart). A minimum-jerk stroke gives 0.5; real aimed movements peak earlier (a longer deceleration).
A censored movement (``Movement.end_censored`` / ``start_censored``: the take cut it) has no duration; one the
take begins in the middle of has no rise time or mean speed either. Peak speed and precision use every movement.
Precision uses ``deixis.pointing``: the angle between the rule's pointing ray and the target at the apex
frame, theta_hat = 1 - angle/pi, and the pointing reward (the paper's variant and the normalised one).
Rays come from the humanoid's poses (forearm: elbow -> wrist; eye-fingertip: eye -> fingertip site), or for
marker takes from elbow, front-head and finger markers where the take has them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from deixis.analysis.roles import MarkerRoles, resolve_roles
from deixis.analysis.segment import SegmentationConfig, stroke_foot
from deixis.body import Pose
from deixis.motion.clip import Movement, Target
from deixis.pointing import RULES, pointing_angle, pointing_reward, quadrant, rule_points, theta_hat

#: Samples of a time-normalised profile: 0 % (start) to 100 % (end) of the movement.
PROFILE_SAMPLES = 101
#: The main stroke ends where the speed falls under this fraction of the rise's peak (the segmenter's threshold).
STROKE_FRACTION = SegmentationConfig().onset_fraction


@dataclass
class ApexPrecision:
    """Pointing precision of one rule at the apex."""

    angle_deg: float
    theta_hat: float
    reward: float
    reward_normalised: float


@dataclass
class MovementMetrics:
    """What the analysis measures of one movement (times in s, speeds in mm/s)."""

    take: str
    index: int
    task: str
    movement: Movement
    target: Target | None
    duration_s: float | None  # None for a censored movement (a take that cuts its start or end)
    rise_time_s: float | None  # None when the take begins mid-movement
    peak_speed_mm_s: float
    mean_speed_mm_s: float | None  # None when the take begins mid-movement
    peak_fraction: float | None = None  # time to peak speed / rise time; None when the take begins mid-movement
    stroke_time_s: float | None = None  # start to the main stroke's end; None when the take begins mid-movement
    stroke_peak_fraction: float | None = None  # time to peak speed / stroke time
    apex: dict[str, ApexPrecision] = field(default_factory=dict)
    speed_profile: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)  # start to end, mm/s
    rise_profile: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)  # start to rise_end, mm/s
    precision_profile: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def hand(self) -> str:
        return self.movement.hand

    @property
    def quadrant(self) -> str | None:
        return None if self.target is None else quadrant(self.target.position)

    def row(self) -> dict[str, Any]:
        """A flat record for the per-movement CSV."""
        m = self.movement
        out: dict[str, Any] = {
            "take": self.take, "index": self.index, "task": self.task, "hand": m.hand,
            "target_id": m.target_id, "quadrant": self.quadrant,
            "start_s": m.start, "rise_end_s": m.rise_end, "hold_end_s": m.hold_end, "end_s": m.end,
            "start_censored": m.start_censored, "end_censored": m.end_censored,
            "duration_s": self.duration_s, "rise_time_s": self.rise_time_s,
            "peak_speed_mm_s": self.peak_speed_mm_s, "mean_speed_mm_s": self.mean_speed_mm_s,
            "peak_fraction": self.peak_fraction, "stroke_time_s": self.stroke_time_s,
            "stroke_peak_fraction": self.stroke_peak_fraction,
        }
        for rule in RULES:
            p = self.apex.get(rule)
            for key in ("angle_deg", "theta_hat", "reward", "reward_normalised"):
                out[f"{rule}_{key}"] = None if p is None else getattr(p, key)
        return out


def time_normalised(times: np.ndarray, values: np.ndarray, t0: float, t1: float,
                    n: int = PROFILE_SAMPLES) -> np.ndarray:
    """``values`` sampled at n points evenly spread over [t0, t1] (linear interpolation)."""
    return np.interp(np.linspace(t0, t1, n), times, values)


def peak_fraction(times: np.ndarray, speed: np.ndarray, t0: float, t1: float) -> float:
    """When ``speed`` peaks within [t0, t1], as a fraction of t1 - t0 (the peak refined by a parabola through the
    fastest frame and its neighbours, kept within the window)."""
    span = _frames(times, t0, t1)
    i = span.start + int(np.argmax(speed[span]))
    t = times[i]
    if 0 < i < len(speed) - 1:
        a, b, c = speed[i - 1], speed[i], speed[i + 1]
        curvature = a - 2 * b + c
        if curvature < 0:
            t += 0.5 * (a - c) / curvature * (times[i + 1] - times[i])
    return float(np.clip((t - t0) / max(t1 - t0, 1e-9), 0.0, 1.0))


def profile_correlation(a: np.ndarray, b: np.ndarray) -> float:
    """How alike two profiles are in shape: their Pearson correlation (1: the same shape at any scale); NaN when
    either is flat."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.std() == 0 or b.std() == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def _frames(times: np.ndarray, t0: float, t1: float) -> slice:
    i0 = int(np.searchsorted(times, t0 - 1e-9))
    i1 = int(np.searchsorted(times, t1 + 1e-9))
    return slice(i0, max(i1, i0 + 1))


Rays = dict[str, tuple[np.ndarray, np.ndarray]]  # rule -> (origin (T, 3), tip (T, 3)) of the pointing ray


def pose_rays(pose: Pose, hand: str) -> Rays:
    """Both rules' pointing rays of ``hand`` over every frame of a pose sequence (``deixis.pointing``)."""
    return {rule: rule_points(pose, hand, rule) for rule in RULES}


def marker_rays(take, hand: str, hand_track: np.ndarray, roles: MarkerRoles | None = None) -> Rays:
    """The rays a marker take has markers for (``deixis.analysis.roles``): forearm = elbow -> hand; eye-fingertip
    = head/eye (the mean of its markers: the front-head pair's midpoint, or an HMD) -> finger."""
    roles = roles or resolve_roles(list(take.labels))
    arm = roles.arms.get(hand, {})
    mean = lambda labels: np.mean([take.marker(label) for label in labels], axis=0)  # noqa: E731
    rays: Rays = {}
    if arm.get("elbow"):
        rays["forearm"] = (mean(arm["elbow"]), hand_track)
    if arm.get("finger") and roles.head:
        rays["eye_fingertip"] = (mean(roles.head), mean(arm["finger"]))
    return rays


def apex_precision(rays: Rays, frame: int, target: Target) -> dict[str, ApexPrecision]:
    """Each available rule's precision at one frame (rules whose markers are missing there are left out)."""
    out = {}
    for rule, (origin, tip) in rays.items():
        angle = float(pointing_angle(origin[frame], tip[frame], target.position))
        if np.isfinite(angle):
            out[rule] = ApexPrecision(float(np.degrees(angle)), float(theta_hat(angle)),
                                      float(pointing_reward(angle, "paper")),
                                      float(pointing_reward(angle, "normalised")))
    return out


def movement_metrics(take: str, index: int, task: str, movement: Movement, speed: np.ndarray, rate: float,
                     rays: Rays | None = None, target: Target | None = None) -> MovementMetrics:
    """Metrics of one movement from its hand's filtered world speed (m/s per frame) and, for precision, the
    pointing rays per rule (``pose_rays`` / ``marker_rays``). Without rays or a target, precision stays empty."""
    times = np.arange(len(speed)) / rate
    m = movement
    whole = _frames(times, m.start, m.end)
    rise = _frames(times, m.start, m.rise_end)
    speed_mm = 1e3 * np.nan_to_num(speed)
    metrics = MovementMetrics(
        take=take, index=index, task=task, movement=m, target=target,
        duration_s=m.duration if m.complete else None,
        rise_time_s=None if m.start_censored else m.rise_time,
        peak_speed_mm_s=float(speed_mm[whole].max()),
        mean_speed_mm_s=None if m.start_censored else float(speed_mm[rise].mean()),
        peak_fraction=None if m.start_censored else peak_fraction(times, speed_mm, m.start, m.rise_end),
        speed_profile=time_normalised(times, speed_mm, m.start, m.end),
        rise_profile=time_normalised(times, speed_mm, m.start, m.rise_end),
    )
    if not m.start_censored:
        stroke_end = float(times[stroke_foot(speed_mm, rise.start, rise.stop - 1, STROKE_FRACTION)])
        metrics.stroke_time_s = stroke_end - m.start
        metrics.stroke_peak_fraction = peak_fraction(times, speed_mm, m.start, stroke_end)
    if rays and target is not None:
        apex_frame = min(int(round(m.rise_end * rate)), len(speed) - 1)
        metrics.apex = apex_precision(rays, apex_frame, target)
        for rule, (origin, tip) in rays.items():
            th = theta_hat(pointing_angle(origin[whole], tip[whole], target.position))
            if np.all(np.isfinite(th)):
                metrics.precision_profile[rule] = time_normalised(times[whole], th, m.start, m.end)
    return metrics
