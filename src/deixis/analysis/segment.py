"""Segmentation: split continuous takes into single-arm pointing movements with their four phase boundaries.

How (after the paper's section III: "peaks in displacement on the sagittal plane"):

1. Hand tracks: the wrist (hand body) of a MotionClip, or the mean of a C3D take's hand markers, in the
   body frame (the chest, or the thorax markers) so that turning the trunk does not move the idle hand,
   and in an outer frame that sees trunk turns but not whole-body sway (a clip's root heading frame; a
   marker take's lab frame). Both are low-pass filtered (2nd-order Butterworth, zero phase, ``cutoff_hz``) and
   differentiated by central differences (``np.gradient``).
2. Each hand's rest position is the median of its lowest frames in the body frame (a hand at rest hangs
   lowest); displacement is the distance from it, in 3-D by default or in the sagittal (x-z) plane
   (``plane="sagittal"``, the paper's wording). 3-D is the default because a hand pointing low to the side
   or back moves mostly sideways: on the synthetic set the smallest sagittal peak is 0.11 m, the smallest
   3-D one 0.21 m, and the sagittal plane with ``min_peak`` 0.15 m misses 5 of 122 movements.
3. Every displacement peak over ``min_peak`` (and ``min_prominence``) marks one movement; neighbouring peaks
   merge unless the hand comes most of the way back between them (``split_fraction``). The hand is at rest
   where displacement stays under the rest level for ``min_rest`` s: in a trunk-led movement toward a low
   back target the body-frame path can cross the rest position mid-rise, which is no rest. A movement that
   the trunk turn does most of (low back targets: 0.1 m of body-frame displacement, 0.35 m or more of
   travel) is an excursion from rest with no such peak that reaches ``min_arm_peak`` in the body frame
   and in which the hand travels ``min_peak`` in the outer frame (the idle hand, carried as far by the
   same turn, does not move in the body frame). The movement's extent runs to where the hand is at rest on
   either side (or to the valley between two movements that never reach rest).
4. Boundaries come from the hand's speed (the larger of outer and body-frame speed, so that an arm move or
   a trunk turn both count), with a threshold at ``onset_fraction`` of the movement's peak speed. A speed
   foot: from the first (last) frame above the threshold, on backward (forward) while speed keeps falling
   (into a hold), or until it is down to 0.5 % of the stroke's peak or to the noise (into rest). start and
   end are the outer feet; hold_end is the foot ending the last still interval before the retraction.
   rise_end (the apex) is the foot of the main stroke, extended over each following speed bump that moves
   the hand at least ``min_correction``: a corrective sub-movement after stopping short is part of the
   rise, while hold sway and noise, which move it less, are not. Without a still interval (no hold),
   rise_end = hold_end = the slowest moment between the strokes where the hand is furthest out.
5. The hand is the one that moves; when both hands move at once, the larger displacement wins.

Real trials (``censored=True``, the default): a take that ends while the finger still holds the point (most
pointing experiments end a trial on a confirmation, with no retraction) or before the hand is back at rest, or
that begins mid-movement, still yields its movement. Its start, rise end and apex are measured as above; the
boundaries the take cut off are marked censored (``Movement.end_censored``: ``end``, and ``hold_end`` when the
hand still holds, are the take's last frame; ``start_censored``: ``start`` is the first frame). Without a
retraction, rise_end is the main stroke's foot moved on over corrective sub-movements, as before a hold.
``censored=False`` restores the older rule: such a movement is skipped with a note. A movement cut by a gap
(NaN) in the hand track is reported in ``Segmentation.notes`` and skipped, never guessed.

Targets (``assign_targets``): movements are taken in time order. A movement's candidates are the targets
shown (onset) before it starts (``onset_tolerance`` allowed) and not yet pointed at, of those the most
recently shown group; if every shown target was pointed at already, the most recently shown ones (pointing
again); if none was shown yet, the one(s) shown nearest in time. Among several candidates (a two-target
selection shows both at once) the one the hand points at best at the apex wins: the smallest angle between
the eye->fingertip ray and the eye->target ray (how people aim); without poses, the first listed.
Targets without onsets count as shown at t=0.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
from scipy.signal import butter, filtfilt, find_peaks

from deixis import transforms as tf
from deixis.analysis.roles import DEFAULT_ROLE_MARKERS, MarkerRoles, resolve_roles
from deixis.body import HANDS, humanoid
from deixis.errors import DeixisError
from deixis.motion.clip import MotionClip, Movement, Target
from deixis.pointing import eye_ray_angle

PLANES = ("sagittal", "3d")
#: Hand marker labels tried in this order, case-insensitively (``deixis.analysis.roles``); every present label
#: of the first group that has any is averaged (a wrist marker pair gives the wrist centre).
DEFAULT_HAND_MARKERS = {hand: DEFAULT_ROLE_MARKERS["hand"][hand] for hand in HANDS}


@dataclass(frozen=True)
class SegmentationConfig:
    """Parameters of the segmentation (SI units). The defaults suit 60-240 Hz recordings of a standing actor.

    A peak needs ``min_peak`` of displacement and ``min_prominence`` (capped at ``min_peak``) above its
    surroundings, or, for a movement the trunk turn does most of, ``min_arm_peak`` of displacement and
    ``min_peak`` of travel in the outer frame; the hand is at rest after ``min_rest`` s near its rest
    position. The rest are described in the module docstring.
    """

    cutoff_hz: float = 10.0
    plane: str = "3d"
    min_peak: float = 0.15
    min_prominence: float = 0.10
    rest_radius: float = 0.05
    onset_fraction: float = 0.05
    split_fraction: float = 0.5
    min_correction: float = 0.018
    min_duration: float = 0.3
    min_track: float = 0.5
    min_rest: float = 0.25
    min_arm_peak: float = 0.06
    censored: bool = True

    def __post_init__(self) -> None:
        if self.plane not in PLANES:
            raise DeixisError(f"segmentation plane must be one of {PLANES}, got {self.plane!r}")
        for name in ("cutoff_hz", "min_peak", "rest_radius", "min_duration", "min_arm_peak"):
            if not getattr(self, name) > 0:
                raise DeixisError(f"segmentation {name} must be positive, got {getattr(self, name)}")
        for name in ("onset_fraction", "split_fraction"):
            if not 0 < getattr(self, name) < 1:
                raise DeixisError(f"segmentation {name} must lie in (0, 1), got {getattr(self, name)}")


@dataclass
class HandSignals:
    """One hand's filtered kinematics at ``rate`` Hz: positions (T, 3) m and speed (T,) m/s in the outer frame
    (for boundaries), displacement (T,) m from ``rest`` in the body frame (for detection and the hand)."""

    hand: str
    rate: float
    positions: np.ndarray
    speed: np.ndarray
    displacement: np.ndarray
    rest: np.ndarray
    body_positions: np.ndarray
    body_speed: np.ndarray

    @property
    def motion(self) -> np.ndarray:
        """Speed for boundaries: the larger of outer and body-frame speed (the arm moving, or the trunk)."""
        return np.fmax(self.speed, self.body_speed)


@dataclass
class Segmentation:
    """Movements found in one take (time order) and what was skipped and why."""

    movements: list[Movement]
    notes: list[str] = field(default_factory=list)
    signals: dict[str, HandSignals] = field(default_factory=dict)


# ----- hand tracks --------------------------------------------------------------------------------
def clip_hand_tracks(clip: MotionClip, pose=None, frame: str = "chest") -> dict[str, np.ndarray]:
    """Wrist (hand body) positions (T, 3) per hand.

    ``frame="chest"``: in the chest body's frame, so that turning the trunk toward a target does not move the
    idle hand (what movements are detected in). ``"root"``: relative to the root, in its heading frame, so
    that trunk turns count but whole-body sway does not (what boundaries are timed in). ``"world"``: world
    positions (what hand speeds are measured in).
    """
    h = humanoid()
    pose = clip.fk() if pose is None else pose
    wrists = {hand: pose.body_pos[:, h.body(f"{hand}_wrist")] for hand in HANDS}
    if frame == "world":
        return wrists
    if frame == "root":
        to_heading = tf.heading_quat_inv(clip.root_quat)
        return {hand: tf.quat_rotate(to_heading, p - clip.root_pos) for hand, p in wrists.items()}
    chest = h.body("chest")
    origin, rot = pose.body_pos[:, chest], pose.body_rot[:, chest]
    return {hand: np.einsum("tji,tj->ti", rot, p - origin) for hand, p in wrists.items()}


#: Plug-in-gait thorax markers: with all four present, marker hand tracks are taken in the thorax frame.
THORAX_MARKERS = ("CLAV", "STRN", "C7", "T10")


def thorax_frame(take) -> tuple[np.ndarray, np.ndarray] | None:
    """(origin (T, 3), rotation (T, 3, 3)) of the thorax from CLAV/STRN/C7/T10, or None without them."""
    by_lower = {label.lower(): label for label in take.labels}
    if not all(m.lower() in by_lower for m in THORAX_MARKERS):
        return None
    clav, strn, c7, t10 = (take.marker(by_lower[m.lower()]) for m in THORAX_MARKERS)
    forward = tf.normalize(0.5 * (clav + strn) - 0.5 * (c7 + t10))
    up = 0.5 * (clav + c7) - 0.5 * (strn + t10)
    up = tf.normalize(up - np.sum(up * forward, axis=-1, keepdims=True) * forward)
    left = np.cross(up, forward)
    return 0.25 * (clav + strn + c7 + t10), np.stack([forward, left, up], axis=-1)


def choose_hand_markers(labels: list[str], markers: dict | None = None, dominant: str = "right") -> dict[str, list[str]]:
    """The marker labels used for each recorded hand: ``markers`` as given (all must exist; the old
    ``{hand: [labels]}`` or a ``deixis.analysis.roles`` spec), else the defaults. An arm without a hand marker
    is left out; a take with none at all is refused."""
    return {hand: arm["hand"] for hand, arm in resolve_roles(labels, markers, dominant).arms.items()}


def marker_hand_tracks(take, markers: dict | None = None, frame: str = "thorax",
                       roles: MarkerRoles | None = None) -> dict[str, np.ndarray]:
    """Hand positions (T, 3) per recorded hand from a MarkerTake: mean of the hand's markers, NaN where any is
    missing.

    ``frame="thorax"``: in the thorax frame when the take has CLAV, STRN, C7 and T10 (else as recorded, which
    must be Z-up with the actor facing +x for the sagittal plane to mean what it says); ``"world"``: as recorded.
    """
    roles = roles or resolve_roles(list(take.labels), markers)
    tracks = {hand: np.mean([take.marker(label) for label in arm["hand"]], axis=0) for hand, arm in roles.arms.items()}
    thorax = thorax_frame(take) if frame == "thorax" else None
    if thorax is None:
        return tracks
    origin, rot = thorax
    return {hand: np.einsum("tji,tj->ti", rot, p - origin) for hand, p in tracks.items()}


# ----- signals ------------------------------------------------------------------------------------
def lowpass(x: np.ndarray, rate: float, cutoff_hz: float) -> np.ndarray:
    """Zero-phase 2nd-order Butterworth low-pass along axis 0 (unfiltered when the run is too short)."""
    if cutoff_hz >= 0.5 * rate:
        return x.copy()
    b, a = butter(2, cutoff_hz / (0.5 * rate))
    pad = 3 * max(len(a), len(b))
    if len(x) <= pad:
        return x.copy()
    return filtfilt(b, a, x, axis=0)


def finite_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges where ``mask`` is True."""
    padded = np.concatenate([[False], mask, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(int)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def rest_position(positions: np.ndarray) -> np.ndarray:
    """Median of the frames within 2 cm of the hand's lowest decile: where a hand hangs at rest."""
    z = positions[:, 2]
    low = z <= np.quantile(z, 0.1) + 0.02
    return np.median(positions[low], axis=0)


def displacement(positions: np.ndarray, rest: np.ndarray, plane: str) -> np.ndarray:
    d = positions - rest
    if plane == "sagittal":
        d = d[:, [0, 2]]
    return np.linalg.norm(d, axis=-1)


def filtered(track: np.ndarray, rate: float, cutoff_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(positions, speed) of a track: low-pass filtered per finite run, central differences; NaN in gaps."""
    pos = np.full_like(track, np.nan)
    speed = np.full(len(track), np.nan)
    for a, b in finite_runs(np.all(np.isfinite(track), axis=-1)):
        pos[a:b] = lowpass(track[a:b], rate, cutoff_hz)
        speed[a:b] = np.linalg.norm(np.gradient(pos[a:b], 1.0 / rate, axis=0), axis=-1) if b - a > 1 else 0.0
    return pos, speed


def hand_speed(track: np.ndarray, rate: float, cutoff_hz: float) -> np.ndarray:
    """Speed (T,) m/s of a position track (see ``filtered``)."""
    return filtered(track, rate, cutoff_hz)[1]


def hand_signals(track: np.ndarray, rate: float, hand: str, config: SegmentationConfig,
                 outer: np.ndarray | None = None) -> HandSignals:
    """Filtered signals of one hand: displacement from ``track`` (body frame), speed and positions from
    ``outer`` (default: ``track``). A frame missing from either is a gap in both."""
    outer = track if outer is None else outer
    ok = np.all(np.isfinite(track), axis=-1) & np.all(np.isfinite(outer), axis=-1)
    gap = np.where(ok[:, None], 0.0, np.nan)
    body, body_speed = filtered(track + gap, rate, config.cutoff_hz)
    pos, speed = filtered(outer + gap, rate, config.cutoff_hz)
    rest = rest_position(body[ok]) if ok.any() else np.zeros(3)
    disp = np.full(len(track), np.nan)
    disp[ok] = displacement(body[ok], rest, config.plane)
    return HandSignals(hand, rate, pos, speed, disp, rest, body, body_speed)


# ----- boundaries ---------------------------------------------------------------------------------
def _foot_backward(v: np.ndarray, peak: int, threshold: float, lo: int, low: float | None = None) -> int:
    """From ``peak`` back to where v falls under ``threshold``; then, with ``low``, on to where it falls to
    ``low`` (a hand coming to rest), else on while it keeps falling (a hand settling into a hold)."""
    i = peak
    while i > lo and v[i] >= threshold:
        i -= 1
    if low is not None:
        while i > lo and v[i] > low:
            i -= 1
        return i
    while i > lo and v[i - 1] < v[i]:
        i -= 1
    return i


def _foot_forward(v: np.ndarray, peak: int, threshold: float, hi: int, low: float | None = None) -> int:
    i = peak
    while i < hi and v[i] >= threshold:
        i += 1
    if low is not None:
        while i < hi and v[i] > low:
            i += 1
        return i
    while i < hi and v[i + 1] < v[i]:
        i += 1
    return i


def _rest_level(disp: np.ndarray, config: SegmentationConfig) -> float:
    """Displacement under which the hand counts as at rest: ``rest_radius``, or more on a noisy rest."""
    near = disp[disp < config.rest_radius]
    if len(near) < 10:
        return config.rest_radius
    noise = 1.4826 * np.median(np.abs(near - np.median(near)))
    return max(config.rest_radius, float(np.median(near) + 6 * noise))


def _merge_peaks(d: np.ndarray, peaks: np.ndarray, config: SegmentationConfig) -> np.ndarray:
    """Merge neighbouring displacement peaks into one movement unless the hand comes most of the way back
    between them (the valley falls under ``split_fraction`` of the lower peak, and by ``min_prominence``):
    equal-height peaks of one hold, or a bent rise path, stay one movement. The higher peak is kept."""
    kept: list[int] = []
    for p in peaks:
        if kept:
            lower = min(d[kept[-1]], d[p])
            valley = d[kept[-1] : p + 1].min()
            if valley > min(config.split_fraction * lower, lower - config.min_prominence):
                if d[p] > d[kept[-1]]:
                    kept[-1] = int(p)
                continue
        kept.append(int(p))
    return np.array(kept, dtype=int)


def _at_rest(near: np.ndarray, min_frames: int) -> np.ndarray:
    """Frames where the hand is at rest: runs of ``near`` (displacement under the rest level) that last at
    least ``min_frames``, or touch the track's first or last frame.

    Why a duration: with a trunk turn toward a back target the hand's path in the body frame can pass
    through its rest position in the middle of the rise (synthetic seeds 1, 2, 6, 11: for up to 0.14 s at
    over 0.2 m/s), which is no rest; a rest between two movements is longer (0.8 s or more in the synthetic
    set). Two movements with a shorter rest between them are still split, at their displacement valley."""
    out = np.zeros(len(near), dtype=bool)
    for r0, r1 in finite_runs(near):
        if r1 - r0 >= min_frames or r0 == 0 or r1 == len(near):
            out[r0:r1] = True
    return out


def _trunk_peaks(d: np.ndarray, peaks: np.ndarray, at_rest: np.ndarray, pos: np.ndarray,
                 config: SegmentationConfig) -> np.ndarray:
    """``peaks`` plus the movements that a trunk turn does most of: an excursion from rest (a run of frames
    not at rest) with no displacement peak in it, whose highest displacement reaches ``min_arm_peak`` in the
    body frame and in which the hand travels ``min_peak`` in the outer frame (``pos``), from where it was at
    rest. Its peak is the excursion's highest displacement.

    Why: pointing at a low target behind, the trunk turns most of the way and the arm moves little relative
    to the chest; on the synthetic seeds such movements peak at only 0.097 m of body-frame displacement
    (under ``min_peak``) while the hand travels 0.35 m or more in the outer frame. The body-frame floor keeps
    the idle hand, which the same turn carries 0.4 m in the outer frame but does not move relative to the
    chest, from counting; the outer travel keeps small arm adjustments from counting."""
    extra = []
    for r0, r1 in finite_runs(~at_rest):
        if np.any((peaks >= r0) & (peaks < r1)):
            continue
        p = r0 + int(np.argmax(d[r0:r1]))
        if d[p] < config.min_arm_peak:
            continue
        home = max(r0 - 1, 0)
        if np.linalg.norm(pos[r0:r1] - pos[home], axis=-1).max() >= config.min_peak:
            extra.append(p)
    return np.sort(np.concatenate([peaks, np.array(extra, dtype=int)])).astype(int)


def _rest_speed(v: np.ndarray, at_rest: np.ndarray) -> float:
    """The median speed at rest: the noise level (0 on clean data). The median ignores the few rest-level
    frames where a movement is just starting or ending."""
    return float(np.median(v[at_rest])) if at_rest.sum() >= 10 else 0.0


def _extents(d: np.ndarray, peaks: np.ndarray, at_rest: np.ndarray) -> list[tuple[int | None, int | None]]:
    """Per displacement peak, the frames (lo, hi) where the hand was last / next at rest (None if never).

    Two peaks with no rest between them are split at the displacement valley.
    """
    out: list[tuple[int | None, int | None]] = []
    for k, p in enumerate(peaks):
        left = np.flatnonzero(at_rest[:p])
        right = np.flatnonzero(at_rest[p:])
        lo = int(left[-1]) if len(left) else None
        hi = int(p + right[0]) if len(right) else None
        if k > 0 and (lo is None or peaks[k - 1] > lo):
            lo = int(peaks[k - 1] + np.argmin(d[peaks[k - 1] : p + 1]))
        if k + 1 < len(peaks) and (hi is None or peaks[k + 1] < hi):
            hi = int(p + np.argmin(d[p : peaks[k + 1] + 1]))
        out.append((lo, hi))
    return out


def _runs_below(v: np.ndarray, threshold: float, i0: int, i1: int) -> list[tuple[int, int]]:
    """[first, last] frames of the runs where v < threshold inside (i0, i1)."""
    return [(i0 + r0, i0 + r1 - 1) for r0, r1 in finite_runs(v[i0 : i1 + 1] < threshold)]


def stroke_foot(v: np.ndarray, i0: int, i1: int, fraction: float) -> int:
    """The end of the main stroke within frames [i0, i1]: where speed ``v``, once above ``fraction`` of its peak
    there, first falls under it again (at the latest i1). Unlike rise_end it neither walks on while the speed
    keeps falling nor extends over corrective sub-movements."""
    threshold = fraction * float(np.nanmax(v[i0 : i1 + 1]))
    i = i0 + int(np.flatnonzero(v[i0 : i1 + 1] >= threshold)[0])
    while i < i1 and v[i] >= threshold:
        i += 1
    return i


def _corrections(v: np.ndarray, pos: tuple[np.ndarray, ...], foot: int, hold_end: int, min_move: float,
                 prominence: float, fraction: float) -> int:
    """The apex after corrective sub-movements: from the main stroke's ``foot``, each following speed bump
    (to the next speed minimum) that moves the hand at least ``min_move`` (in any frame of ``pos``) extends
    the rise to its own foot (``fraction`` of its peak speed); the first that moves it less (sway, noise)
    is the hold."""
    while foot < hold_end:
        # The retraction's rise past hold_end closes the last bump (the -inf pad).
        minima, _ = find_peaks(np.append(-v[foot : hold_end + 1], -np.inf), prominence=prominence)
        if not len(minima):  # no speed bump that ends before the retraction: the hold has begun
            break
        nxt = min(foot + int(minima[0]), hold_end)
        if max(np.linalg.norm(p[nxt] - p[foot]) for p in pos) < min_move:
            break
        top = foot + int(np.argmax(v[foot : nxt + 1]))
        foot = max(foot + 1, _foot_forward(v, top, fraction * v[top], nxt))
    return foot


def _phases(v: np.ndarray, pos: tuple[np.ndarray, ...], d: np.ndarray, lo: int, hi: int, lo_bound: int,
            hi_bound: int, config: SegmentationConfig, noise: float = 0.0, open_start: bool = False,
            open_end: bool = False) -> tuple[int, int, int, int]:
    """(start, rise_end, hold_end, end) frames of the movement whose hand leaves and regains rest at (lo, hi).

    The threshold is ``onset_fraction`` of the movement's peak speed, and at least 4 x the speed noise at
    rest (``noise``, its median), so that noise neither starts a movement nor ends one early. start and
    end walk out from the outermost frames above it to 0.5 % of their own stroke's peak (or 1.5 x noise):
    not to the very bottom, where the low-pass filter smears a sharp onset earlier in time. hold_end is the
    foot that ends the last still interval before the retraction; rise_end the main stroke's foot, moved
    on over corrective sub-movements (``_corrections``; distances in every frame of ``pos``, outer and
    body, as a trunk turn can complete the aim as well as an arm move). Without a still interval,
    rise_end = hold_end = the slowest moment between the strokes where the hand is furthest out.

    ``open_start`` / ``open_end``: the take cuts the movement at ``lo`` / ``hi`` (its first / last frame), which
    become start / end. With ``open_end`` and the hand still out (no retraction in the take: displacement at
    the last frame above half the peak's), hold_end = end = ``hi`` and rise_end is the main stroke's foot
    moved on over corrective sub-movements up to the take's end.
    """
    if open_end and d[hi] > 0.5 * d[lo : hi + 1].max():
        return _open_phases(v, pos, lo, hi, lo_bound, config, noise, open_start)
    peak = v[lo : hi + 1].max()
    if open_start and d[lo] > 0.5 * d[lo : hi + 1].max():
        # The take begins on the hold: the rise is before it (start = rise_end = lo); hold_end is the foot of
        # the retraction's first stroke, end as usual.
        threshold = max(config.onset_fraction * peak, min(4.0 * noise, 0.25 * peak))
        active = np.flatnonzero(v[lo : hi + 1] >= threshold) + lo
        first, last = int(active[0]), int(active[-1])
        hold_end = _foot_backward(v, first, threshold, lo)
        retract_peak = v[first : last + 1].max()
        end = hi if open_end else _foot_forward(v, last, threshold, hi_bound,
                                                min(threshold, max(1.5 * noise, 0.005 * retract_peak)))
        return lo, lo, hold_end, max(end, hold_end)
    threshold = max(config.onset_fraction * peak, min(4.0 * noise, 0.25 * peak))
    active = np.flatnonzero(v[lo : hi + 1] >= threshold) + lo
    first, last = int(active[0]), int(active[-1])
    still = _runs_below(v, threshold, first, last)
    # Rest levels relative to each stroke's own peak: a slow retraction after a fast rise ends gently.
    rise_peak = v[first : (still[0][0] if still else last) + 1].max()
    retract_peak = v[(still[-1][1] if still else first) : last + 1].max()
    start = _foot_backward(v, first, threshold, lo_bound, min(threshold, max(1.5 * noise, 0.005 * rise_peak)))
    end = _foot_forward(v, last, threshold, hi_bound, min(threshold, max(1.5 * noise, 0.005 * retract_peak)))
    if still:
        hold_end = _foot_backward(v, still[-1][1] + 1, threshold, still[-1][0])
        rise_end = _corrections(v, pos, _foot_forward(v, first, threshold, hold_end), hold_end,
                                config.min_correction, max(2.0 * noise, 0.1 * threshold), config.onset_fraction)
        return (lo if open_start else start), rise_end, hold_end, (hi if open_end else end)
    minima, _ = find_peaks(-v[first : last + 1])
    if not len(minima):
        apex = first + int(np.argmax(d[first : last + 1]))
    else:
        apex = first + int(minima[np.argmax(d[first + minima])])
    if open_start:
        start = lo
    if open_end:
        end = hi
    return start, apex, apex, end


def _open_phases(v: np.ndarray, pos: tuple[np.ndarray, ...], lo: int, hi: int, lo_bound: int,
                 config: SegmentationConfig, noise: float, open_start: bool) -> tuple[int, int, int, int]:
    """(start, rise_end, hold_end, end) of a movement that the take ends on its hold (see ``_phases``): the rise
    is the first stroke above threshold, extended over corrective sub-movements; hold_end = end = ``hi``."""
    peak = v[lo : hi + 1].max()
    threshold = max(config.onset_fraction * peak, min(4.0 * noise, 0.25 * peak))
    active = np.flatnonzero(v[lo : hi + 1] >= threshold) + lo
    first = int(active[0])
    foot = _foot_forward(v, first, threshold, hi)
    rise_peak = v[first : foot + 1].max()
    start = lo if open_start else _foot_backward(v, first, threshold, lo_bound,
                                                 min(threshold, max(1.5 * noise, 0.005 * rise_peak)))
    rise_end = _corrections(v, pos, foot, hi, config.min_correction, max(2.0 * noise, 0.1 * threshold),
                            config.onset_fraction)
    return start, min(rise_end, hi), hi, hi


def segment_hand(sig: HandSignals, config: SegmentationConfig) -> tuple[list[tuple[Movement, float]], list[str]]:
    """Movements of one hand as (movement, peak displacement) pairs, plus notes on what was skipped."""
    notes: list[str] = []
    found: list[tuple[Movement, float]] = []
    ok = np.isfinite(sig.displacement)
    dt = 1.0 / sig.rate
    for a, b in finite_runs(ok):
        if (b - a) * dt < config.min_track:
            notes.append(f"{sig.hand} hand track from {a * dt:.2f} s is under {config.min_track} s between gaps; "
                         "skipped")
            continue
        d, v = sig.displacement[a:b], sig.motion[a:b]
        # Pad with the lowest value so that a peak at the very first or last frame still counts as a peak.
        floor = [float(d.min())]
        peaks, _ = find_peaks(np.concatenate([floor, d, floor]), height=config.min_peak,
                              prominence=min(config.min_prominence, config.min_peak))
        peaks = _merge_peaks(d, peaks - 1, config)
        at_rest = _at_rest(d <= _rest_level(d, config), int(np.ceil(config.min_rest * sig.rate)))
        peaks = _trunk_peaks(d, peaks, at_rest, sig.positions[a:b], config)
        extents = _extents(d, peaks, at_rest)
        noise = _rest_speed(v, at_rest)
        for k, (p, ext) in enumerate(zip(peaks, extents)):
            t_peak = (a + p) * dt
            open_start = open_end = False
            lo, hi = ext
            if lo is None or hi is None:
                cut_start, cut_end = lo is None, hi is None
                at_gap = (cut_start and a > 0) or (cut_end and b < len(ok))
                if at_gap or not config.censored:
                    where = "a gap in the hand track" if at_gap else ("the take's start" if cut_start else "the take's end")
                    notes.append(f"{sig.hand} hand movement peaking at {t_peak:.2f} s is cut by {where}; skipped")
                    continue
                open_start, open_end = cut_start, cut_end
                lo = 0 if cut_start else lo
                hi = len(d) - 1 if cut_end else hi
            # The speed feet may lie outside (lo, hi) (displacement lags speed), but never past a neighbour's peak.
            lo_bound = int(peaks[k - 1]) if k > 0 else 0
            hi_bound = int(peaks[k + 1]) if k + 1 < len(peaks) else len(d) - 1
            if found and found[-1][0].hand == sig.hand:
                lo_bound = max(lo_bound, int(round(found[-1][0].end * sig.rate)) - a)
            frames = _phases(v, (sig.positions[a:b], sig.body_positions[a:b]), d, lo, hi, min(lo_bound, lo),
                             max(hi_bound, hi), config, noise, open_start, open_end)
            if (frames[3] - frames[0]) * dt < config.min_duration:
                notes.append(f"{sig.hand} hand movement peaking at {t_peak:.2f} s lasts under "
                             f"{config.min_duration} s; skipped")
                continue
            found.append((Movement(sig.hand, *[(a + i) * dt for i in frames], start_censored=open_start,
                                   end_censored=open_end), float(d[p])))
    return found, notes


def resolve_hands(found: list[tuple[Movement, float]]) -> tuple[list[Movement], list[str]]:
    """Keep, of movements of different hands that overlap in time, the one with the larger displacement."""
    notes = []
    kept: list[tuple[Movement, float]] = []
    for m, peak in sorted(found, key=lambda mp: -mp[1]):
        clash = next((k for k, _ in kept if k.start < m.end and m.start < k.end), None)
        if clash is None:
            kept.append((m, peak))
        else:
            notes.append(f"{m.hand} hand moved ({m.start:.2f}-{m.end:.2f} s) while the {clash.hand} hand pointed; "
                         "counted as one movement of the hand that moved more")
    return sorted((m for m, _ in kept), key=lambda m: m.start), notes


def segment_tracks(tracks: dict[str, np.ndarray], rate: float, config: SegmentationConfig | None = None,
                   outer: dict[str, np.ndarray] | None = None) -> Segmentation:
    """Movements from per-hand position tracks (T, 3), metres, sampled at ``rate`` Hz (NaN for gaps).

    ``tracks`` are in the body frame (peaks and the hand); ``outer`` (default: ``tracks``) gives the
    speeds and positions the boundaries come from: a trunk turn that completes the pointing counts there.
    """
    config = config or SegmentationConfig()
    found: list[tuple[Movement, float]] = []
    notes: list[str] = []
    signals = {}
    for hand, track in tracks.items():
        track = np.asarray(track, float)
        if track.ndim != 2 or track.shape[1] != 3:
            raise DeixisError(f"{hand} hand track must have shape (T, 3), got {track.shape}")
        outer_track = track if outer is None else np.asarray(outer[hand], float)
        if outer_track.shape != track.shape:
            raise DeixisError(f"{hand} hand outer track has shape {outer_track.shape}, expected {track.shape}")
        gaps = finite_runs(~(np.all(np.isfinite(track), axis=-1) & np.all(np.isfinite(outer_track), axis=-1)))
        for g0, g1 in gaps:
            notes.append(f"{hand} hand track has a gap (NaN) from {g0 / rate:.2f} to {(g1 - 1) / rate:.2f} s")
        if len(gaps) == 1 and gaps[0] == (0, len(track)):
            continue
        sig = hand_signals(track, rate, hand, config, outer_track)
        signals[hand] = sig
        hand_found, hand_notes = segment_hand(sig, config)
        found += hand_found
        notes += hand_notes
    movements, clash_notes = resolve_hands(found)
    return Segmentation(movements, notes + clash_notes, signals)


def apex_aim(clip: MotionClip, pose=None):
    """aim(movement, target) -> the eye-fingertip ray's angle off the target at the movement's apex (rad)."""
    pose = clip.fk() if pose is None else pose

    def aim(m: Movement, target: Target) -> float:
        i = min(int(round(m.rise_end * clip.fps)), clip.n_frames - 1)
        one = pose[i]
        return float(eye_ray_angle(one, m.hand, target.position))

    return aim


def segment_clip(clip: MotionClip, config: SegmentationConfig | None = None, pose=None) -> Segmentation:
    """Movements of a MotionClip, with targets assigned from ``clip.targets``."""
    pose = clip.fk() if pose is None else pose
    seg = segment_tracks(clip_hand_tracks(clip, pose), clip.fps, config, clip_hand_tracks(clip, pose, "root"))
    seg.movements = assign_targets(seg.movements, clip.targets, apex_aim(clip, pose))
    return seg


def segment_markers(take, markers: dict | None = None, config: SegmentationConfig | None = None,
                    targets: list[Target] | None = None, roles: MarkerRoles | None = None) -> Segmentation:
    """Movements of a MarkerTake (C3D or CSV), from the hand markers chosen by label (``roles``, else
    ``markers`` or the defaults: ``deixis.analysis.roles``)."""
    roles = roles or resolve_roles(list(take.labels), markers)
    seg = segment_tracks(marker_hand_tracks(take, roles=roles), take.rate, config,
                         marker_hand_tracks(take, frame="world", roles=roles))
    seg.movements = assign_targets(seg.movements, targets or [])
    return seg


# ----- targets ------------------------------------------------------------------------------------
def assign_targets(movements: list[Movement], targets: list[Target],
                   aim: Callable[[Movement, Target], float] | None = None,
                   onset_tolerance: float = 0.25) -> list[Movement]:
    """Movements with ``target_id`` set by the rule in this module's docstring (unchanged without targets)."""
    if not targets:
        return list(movements)
    onsets = [0.0 if t.onset is None else float(t.onset) for t in targets]
    used: set[int] = set()
    out = []
    for m in sorted(movements, key=lambda m: m.start):
        shown = [i for i in range(len(targets)) if onsets[i] <= m.start + onset_tolerance]
        fresh = [i for i in shown if i not in used]
        pool = fresh or shown
        if pool:  # the most recently shown group of (fresh) targets
            latest = max(onsets[i] for i in pool)
            pool = [i for i in pool if onsets[i] == latest]
        else:
            nearest = min(abs(o - m.start) for o in onsets)
            pool = [i for i in range(len(targets)) if abs(onsets[i] - m.start) == nearest]
        pick = min(pool, key=lambda i: aim(m, targets[i])) if aim is not None and len(pool) > 1 else pool[0]
        used.add(pick)
        out.append(replace(m, target_id=targets[pick].id))
    return out

