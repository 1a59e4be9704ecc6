"""One synthetic pointing movement in joint space: rise, hold with sway, retraction; and the hand-speed
measures the generator is calibrated against (Table II).

The rise is a minimum-jerk stroke from the rest pose toward the apex pose (Flash & Hogan 1985), or, for the
sphere distribution, a skewed stroke whose speed peaks before mid-rise (``peak_at`` < 0.5: a longer
deceleration into the target, as in aimed movements; docs/design.md D31). A fast
stroke may carry a short cruise at peak speed; an "uncertain" one stops just short of the apex and hovers
there before a small corrective sub-movement onto it. A bump in the elbow (or outward in the shoulder) bends
the hand's path, which sets its length. The hold sways a little; the retraction is another minimum-jerk
stroke back to rest. Hand speeds are always measured on the forward-kinematics wrist trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from deixis.body import humanoid, wrist_positions
from deixis.motion.profiles import minimum_jerk

MIN_JERK_PEAK = 1.875  # peak / mean speed of a minimum-jerk stroke
PATH_SAMPLES = 64  # points along a joint-space path used to measure its hand path
BUMP_RANGE = (0.0, 1.2)  # rad of extra elbow flexion at mid-stroke: lengthens the hand path
CRUISE_MIN = 0.45  # smallest bell share of a stroke with a cruise (1 = pure minimum jerk)
HOVER_SHARE = 0.15  # the hovering pose stops this share of the joint-space way short of the apex
MIN_HOVER_TIME = 0.12  # s
MAX_HOVER_TIME = 0.6  # s: longer, and the slow sub-movement would pass for a hold
MIN_HOLD = 0.45  # s


def _beta_exponents(peak_at: float) -> tuple[float, float]:
    """Exponents (a, b) of the speed profile tau^a (1 - tau)^b that peaks at ``peak_at``; the smaller is 2, so that
    speed and acceleration start and end at zero (a = b = 2 is minimum jerk)."""
    if peak_at <= 0.5:
        return 2.0, 2.0 * (1.0 - peak_at) / peak_at
    return 2.0 * peak_at / (1.0 - peak_at), 2.0


def skewed_stroke(x: np.ndarray, peak_at: float) -> np.ndarray:
    """Progress in [0, 1] of a stroke whose speed tau^a (1 - tau)^b peaks at ``peak_at`` of its duration (the
    regularised incomplete beta function); ``peak_at`` = 0.5 is exactly ``minimum_jerk``."""
    if peak_at == 0.5:
        return minimum_jerk(x)
    from scipy.special import betainc

    a, b = _beta_exponents(peak_at)
    return betainc(a + 1.0, b + 1.0, np.clip(x, 0.0, 1.0))


def skewed_peak(peak_at: float) -> float:
    """Peak / mean speed of ``skewed_stroke`` (1.875 for minimum jerk)."""
    if peak_at == 0.5:
        return MIN_JERK_PEAK
    from scipy.special import beta

    a, b = _beta_exponents(peak_at)
    return float(peak_at**a * (1.0 - peak_at) ** b / beta(a + 1.0, b + 1.0))


def stroke_profile(tau: np.ndarray, bell: float = 1.0, peak_at: float = 0.5) -> np.ndarray:
    """Progress s(tau) in [0, 1] over tau in [0, 1]: the stroke's acceleration and deceleration parts (together
    ``bell`` of the time, split at ``peak_at``) around a cruise at peak speed; ``bell`` = 1 is no cruise, and
    ``peak_at`` = 0.5 with ``bell`` = 1 is pure minimum jerk."""
    tau = np.clip(np.asarray(tau, float), 0.0, 1.0)
    if bell >= 1.0:
        return skewed_stroke(tau, peak_at)
    if peak_at == 0.5:  # the published dataset's formula, kept to the bit
        half = bell / 2.0
        cruise = 1.0 - bell
        total = bell / 2.0 + MIN_JERK_PEAK * cruise + bell / 2.0
        up = bell * minimum_jerk(np.minimum(tau, half) / bell)
        mid = MIN_JERK_PEAK * np.clip(tau - half, 0.0, cruise)
        down = bell * (minimum_jerk(0.5 + np.clip(tau - half - cruise, 0.0, half) / bell) - 0.5)
        return (up + mid + down) / total
    rise, cruise = bell * peak_at, 1.0 - bell
    at_peak = skewed_stroke(np.array(peak_at), peak_at)
    total = bell + skewed_peak(peak_at) * cruise
    up = bell * skewed_stroke(np.minimum(tau, rise) / bell, peak_at)
    mid = skewed_peak(peak_at) * np.clip(tau - rise, 0.0, cruise)
    down = bell * (skewed_stroke(peak_at + np.clip(tau - rise - cruise, 0.0, bell - rise) / bell, peak_at) - at_peak)
    return (up + mid + down) / total


@dataclass
class RisePath:
    """The joint-space path of a rise: rest -> vias -> (hover pose) -> apex, with a mid-stroke bump.

    The via pose puts the wrist at the middle of the straight line from rest to apex, so the hand's path is nearly straight, as in human reaching; the bump bends it, longer.
    """

    rest: np.ndarray
    apex: np.ndarray
    hand: str
    via: np.ndarray | None = None
    bump: float = 0.0
    hover_offset: np.ndarray | None = None  # joint offset of the hover pose, None = no hover

    @property
    def hover_pose(self) -> np.ndarray:
        if self.hover_offset is None:
            return self.apex
        return self.apex + HOVER_SHARE * (self.rest - self.apex) + self.hover_offset

    def _bump_direction(self) -> np.ndarray:
        d = np.zeros_like(self.rest)
        d[humanoid().joint(f"{self.hand}_elbow")] = 1.0
        return d

    def main(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, float)[..., None]
        end = self.hover_pose
        if self.via is None:
            q = self.rest + s * (end - self.rest)
        else:  # the quadratic through rest (s=0), the via pose (s=1/2) and the end pose (s=1)
            via = np.asarray(self.via).reshape(-1)
            q = self.rest * (1 - s) * (1 - 2 * s) + via * 4 * s * (1 - s) + end * s * (2 * s - 1)
        return q + self.bump * np.sin(np.pi * s) ** 2 * self._bump_direction()

    def hover(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, float)[..., None]
        return self.hover_pose + s * (self.apex - self.hover_pose)


def path_length(joints: np.ndarray, hand: str) -> float:
    p = wrist_positions(joints, hand)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=-1).sum())


class PathSpeed:
    """|d wrist / ds| along a joint-space path, sampled once, so that the peak hand speed of any stroke
    profile along it needs no further forward kinematics."""

    def __init__(self, path_fn, hand: str, n: int = 201):
        self.s = np.linspace(0.0, 1.0, n)
        p = wrist_positions(path_fn(self.s), hand)
        self.gain = np.linalg.norm(np.gradient(p, self.s, axis=0), axis=-1)
        self.length = float(np.linalg.norm(np.diff(p, axis=0), axis=-1).sum())

    def unit_peak(self, bell: float = 1.0, n: int = 241, peak_at: float = 0.5) -> float:
        """Peak hand speed (m/s) of a stroke lasting 1 s with the given profile."""
        tau = np.linspace(0.0, 1.0, n)
        s = stroke_profile(tau, bell, peak_at)
        return float((np.interp(s, self.s, self.gain) * np.gradient(s, tau)).max())


def unit_peak(path_fn, hand: str, bell: float = 1.0) -> float:
    """Peak hand speed (m/s) of a stroke along ``path_fn`` lasting 1 s with the given profile."""
    return PathSpeed(path_fn, hand).unit_peak(bell)


@dataclass
class MovementPlan:
    """Everything that fixes one movement's trajectory; times in seconds from the movement's start."""

    hand: str
    path: RisePath
    main_time: float
    main_bell: float
    hover_time: float  # the slow corrective sub-movement from the hover pose onto the apex
    hold_time: float
    retract_time: float
    sway: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # rows: joint, amplitude, frequency, phase
    peak_at: float = 0.5  # where the main stroke's speed peaks, as a share of its duration

    @property
    def rise_time(self) -> float:
        return self.main_time + self.hover_time

    @property
    def duration(self) -> float:
        return self.rise_time + self.hold_time + self.retract_time

    def joints(self, t: np.ndarray) -> np.ndarray:
        """Joint angles (len(t), 28) at movement times t (rest outside [0, duration])."""
        t = np.asarray(t, float)
        out = np.tile(self.path.rest, (len(t), 1))
        r1 = self.main_time
        r2 = self.rise_time
        h_end = r2 + self.hold_time
        end = self.duration
        m = (t >= 0) & (t < r1)
        out[m] = self.path.main(stroke_profile(t[m] / r1, self.main_bell, self.peak_at))
        if self.hover_time > 0:
            m = (t >= r1) & (t < r2)
            out[m] = self.path.hover(minimum_jerk((t[m] - r1) / self.hover_time))
        m = (t >= r2) & (t < h_end)
        out[m] = self.path.apex + self._sway(t[m] - r2)
        m = (t >= h_end) & (t <= end)
        s = minimum_jerk((t[m] - h_end) / self.retract_time)[:, None]
        out[m] = self.path.apex + s * (self.path.rest - self.path.apex)
        return out

    def _sway(self, t: np.ndarray) -> np.ndarray:
        """Small sway of the held arm, faded in and out so that speed stays continuous."""
        out = np.zeros((len(t), len(self.path.rest)))
        window = np.sin(np.pi * np.clip(t / max(self.hold_time, 1e-9), 0, 1)) ** 2
        for joint, amp, freq, phase in self.sway:
            out[:, int(joint)] += amp * window * np.sin(2 * np.pi * freq * t + phase)
        return out


@dataclass(frozen=True)
class HandStats:
    """Table II's measures of one movement: duration and rise time (s), peak and mean-over-rise speed (m/s)."""

    duration: float
    rise_time: float
    peak_speed: float
    mean_speed: float


def hand_stats(wrist: np.ndarray, fps: float, start: float, rise_end: float, end: float) -> HandStats:
    """Measure a movement on a wrist trajectory: speeds by central differences of positions."""
    speed = np.linalg.norm(np.gradient(wrist, 1.0 / fps, axis=0), axis=-1)
    t = np.arange(len(wrist)) / fps
    rise = (t >= start - 1e-9) & (t <= rise_end + 1e-9)
    whole = (t >= start - 1e-9) & (t <= end + 1e-9)
    return HandStats(end - start, rise_end - start, float(speed[whole].max()), float(speed[rise].mean()))


@dataclass(frozen=True)
class Desired:
    """Table II targets for one movement."""

    rise_time: float
    mean_speed: float
    peak_speed: float
    duration: float


def plan_movement(rest: np.ndarray, apex: np.ndarray, via: np.ndarray | None, hand: str, want: Desired,
                  rng: np.random.Generator, peak_at: float = 0.5) -> MovementPlan:
    """A movement whose measured hand statistics come as close to ``want`` as the geometry allows.

    Rise time is met exactly; the path's bump sets its length to mean_speed x rise_time (within the bump's
    range); the stroke's cruise share or a hover sets the peak; the hold fills the duration. ``peak_at`` skews
    the main stroke (0.5: symmetric).
    """
    h = humanoid()
    ratio_wanted = want.peak_speed / want.mean_speed
    plain = PathSpeed(RisePath(rest, apex, hand, via).main, hand)
    c0 = plain.unit_peak(peak_at=peak_at) / plain.length
    hover = ratio_wanted > c0 * 1.03
    offset = None
    if hover:
        offset = np.zeros_like(rest)
        for name in (f"{hand}_shoulder_x", f"{hand}_shoulder_y", f"{hand}_shoulder_z"):
            offset[h.joint(name)] = rng.normal(0.0, np.deg2rad(1.5))
    target_length = want.mean_speed * want.rise_time

    def rise_length(bump: float) -> float:
        p = RisePath(rest, apex, hand, via, bump, offset)
        s = np.linspace(0, 1, PATH_SAMPLES)
        length = path_length(p.main(s), hand)
        if offset is not None:
            length += path_length(p.hover(s), hand)
        return length

    bump = _solve_monotone(rise_length, target_length, *BUMP_RANGE, decreasing=False)
    path = RisePath(rest, apex, hand, via, bump, offset)
    rise = want.rise_time
    main_time, bell, hover_time = rise, 1.0, 0.0
    speed = PathSpeed(path.main, hand)
    if hover:
        # The main stroke meets the peak; the sub-movement takes the rest (at most MAX_HOVER_TIME), and
        # must stay slow (at most half the peak) to read as a correction, not a second stroke.
        main_time = max(speed.unit_peak(peak_at=peak_at) / want.peak_speed, rise - MAX_HOVER_TIME)
        hover_time = rise - main_time
        slowest = max(MIN_HOVER_TIME, 2.0 * PathSpeed(path.hover, hand).unit_peak() / want.peak_speed)
        if hover_time < slowest:  # too little time left to hover: one plain stroke instead
            hover = False
            path = RisePath(rest, apex, hand, via, bump, None)
            speed = PathSpeed(path.main, hand)
            main_time, hover_time = rise, 0.0
    if not hover:
        # The cruise lowers the peak of a stroke of fixed duration: find the bell share that meets it.
        bell = _solve_monotone(lambda b: speed.unit_peak(b, peak_at=peak_at) / rise, want.peak_speed, CRUISE_MIN, 1.0,
                               decreasing=False)
    peak = speed.unit_peak(bell, peak_at=peak_at) / main_time
    retract_time = retract_unit_peak(rest, apex, hand) / max(peak, want.peak_speed) * rng.uniform(1.0, 1.1)
    hold = max(MIN_HOLD, want.duration - rise - retract_time)
    sway = _sway_terms(rng, hand)
    return MovementPlan(hand, path, main_time, bell, hover_time, hold, retract_time, sway, peak_at)


def retract_unit_peak(rest: np.ndarray, apex: np.ndarray, hand: str) -> float:
    """Peak hand speed of the retraction (apex -> rest, minimum jerk) if it lasted 1 s."""
    return unit_peak(lambda s: apex + np.asarray(s)[..., None] * (rest - apex), hand)


def _sway_terms(rng: np.random.Generator, hand: str) -> np.ndarray:
    h = humanoid()
    joints = [h.joint(f"{hand}_shoulder_x"), h.joint(f"{hand}_shoulder_y"), h.joint("chest_z")]
    return np.array([[j, np.deg2rad(rng.uniform(0.15, 0.45)), rng.uniform(0.25, 0.7), rng.uniform(0, 2 * np.pi)]
                     for j in joints])


def _solve_monotone(fn, target: float, lo: float, hi: float, decreasing: bool, iters: int = 16) -> float:
    """x in [lo, hi] with fn(x) ~ target for a monotone fn (clamped to the interval's ends)."""
    f_lo, f_hi = fn(lo), fn(hi)
    if decreasing:
        if target >= f_lo:
            return lo
        if target <= f_hi:
            return hi
    else:
        if target <= f_lo:
            return lo
        if target >= f_hi:
            return hi
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        above = fn(mid) > target
        if above == decreasing:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
