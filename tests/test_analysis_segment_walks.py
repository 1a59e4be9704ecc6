"""The segmenter's walk rules and edge cases on hand-made signals: speed profiles, displacement curves and
rest masks small enough that every expected frame is worked out by hand, and wrist tracks with a known onset,
hold and retraction. ``test_analysis_segment.py`` checks boundaries on whole takes to 0.1 s; these pin the
rules themselves (where a walk stops, which run counts as rest, which peaks merge), so that an off-by-one or a
flipped condition fails here even where the humanoid takes never reach it."""

import numpy as np
import pytest

from deixis.analysis import segment as sg
from deixis.analysis.segment import SegmentationConfig
from deixis.motion.c3d import MarkerTake

pytestmark = pytest.mark.pinned  # the rules behind Tables I-II, in seconds: they run first

CONFIG = SegmentationConfig()
RATE = 100.0


# ----- the speed-foot walks --------------------------------------------------------------------------------------
def test_a_backward_walk_settles_into_a_hold_but_never_past_its_bound():
    v = np.array([0.5, 1.0, 2.0, 3.0, 0.1])
    # From the peak (3) down to the first frame under the threshold (2.0 at 2), then on while speed keeps
    # falling toward the past: frames 1 and 0, the first frame of the track.
    assert sg._foot_backward(v, 3, 2.5, 0) == 0
    assert sg._foot_backward(v, 3, 2.5, 1) == 1  # the bound stops it
    assert sg._foot_backward(v, 3, 2.5, 2) == 2


def test_a_backward_walk_to_rest_stops_at_the_low_level_or_the_bound():
    v = np.array([0.0, 0.01, 0.02, 0.2, 1.0, 2.0])
    assert sg._foot_backward(v, 5, 0.5, 0, low=0.01) == 1  # the first frame at or under low
    assert sg._foot_backward(v, 5, 0.5, 3, low=0.01) == 3
    assert sg._foot_backward(np.array([0.5, 1.0, 2.0]), 2, 1.5, 0, low=0.1) == 0  # above low at the bound


def test_a_backward_walk_stops_on_a_plateau_and_at_its_bound_while_above_the_threshold():
    # Speed at exactly the threshold is above it: the walk goes through the plateau at 1.0 to frame 0.
    assert sg._foot_backward(np.array([0.3, 1.0, 1.0, 2.0]), 3, 1.0, 0) == 0
    # Still over the threshold at the bound: the bound, even when the track starts there.
    v = np.array([0.0, 0.0, 2.0, 2.0, 3.0])
    assert sg._foot_backward(v, 4, 1.0, 3) == 3
    assert sg._foot_backward(np.array([3.0, 3.0, 3.0]), 2, 1.0, 0) == 0
    assert sg._foot_backward(np.array([0.2, 0.5, 0.5, 1.0, 2.0]), 4, 1.5, 0) == 2  # a level frame ends the fall


def test_a_forward_walk_stops_at_the_low_level_or_at_its_bound():
    v = np.array([2.0, 1.0, 0.5, 0.3, 0.1, 0.0])
    assert sg._foot_forward(v, 0, 1.5, 5, low=0.1) == 4  # the first frame at or under 0.1
    assert sg._foot_forward(v, 0, 1.5, 3, low=0.1) == 3  # still above it at the bound: the bound
    assert sg._foot_forward(v, 0, 1.5, 5) == 5  # no low: on while it keeps falling
    assert sg._foot_forward(v, 0, 1.5, 4) == 4
    assert sg._foot_forward(np.array([2.0, 1.0, 0.5, 0.5, 0.2]), 0, 1.5, 4) == 2  # a level frame ends the fall
    assert sg._foot_forward(np.array([2.0, 1.0, 1.0, 0.3]), 0, 1.0, 3) == 3  # through a plateau at the threshold
    assert sg._foot_forward(np.array([3.0, 3.0, 3.0]), 0, 1.0, 2) == 2  # over it up to the bound: the bound


def test_the_main_stroke_ends_where_speed_first_falls_under_its_fraction_of_the_window_peak():
    # Window [1, 6]: frame 0 and frame 7 lie outside it, however fast.
    a = np.array([5.0, 0.0, 1.8, 3.0, 1.6, 0.5, 4.0, 10.0])
    assert sg.stroke_foot(a, 1, 6, 0.5) == 4  # threshold 2 (half of 4): over it from frame 3, under at 4
    assert sg.stroke_foot(a, 1, 6, 0.9) == 6  # only the window's last frame is over 3.6: at the latest i1
    at = np.array([5.0, 0.0, 1.8, 3.0, 2.0, 0.5, 4.0, 10.0])
    assert sg.stroke_foot(at, 1, 6, 0.5) == 5  # a frame at exactly the threshold is still the stroke
    first = np.array([5.0, 0.0, 2.0, 0.1, 3.0, 1.6, 4.0, 10.0])
    assert sg.stroke_foot(first, 1, 6, 0.5) == 3  # the stroke starts at the first frame at the threshold


def stroke(*pieces) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """A speed profile (m/s at RATE) from pieces (a number: that many frames at rest; a list: those velocities
    along x, negative moving back), and the positions it gives, as the (outer, body) pair the phase rules read."""
    vel = np.concatenate([np.zeros(p) if isinstance(p, int) else np.asarray(p, float) for p in pieces])
    x = np.concatenate([[0.0], np.cumsum(vel[1:] + vel[:-1]) / (2 * RATE)])
    pos = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    return np.abs(vel), (pos, pos)


MAIN = [0.3, 1.0, 2.0, 1.0, 0.3]  # the main stroke: peak 2 m/s


@pytest.mark.parametrize("noise, twitch, counts", [
    (0.0, 0.06, False), (0.0, 0.1, True),  # noise 0: threshold 5 % of the peak (0.1 m/s), inclusive
    (0.05, 0.15, False), (0.05, 0.22, True),  # 4 x noise (0.2 m/s) when that is more
    (0.15, 0.55, True),  # but at most a quarter of the peak (0.5 m/s)
])
def test_an_open_rise_starts_at_the_first_frame_over_the_onset_threshold(noise, twitch, counts):
    # A one-frame twitch (frame 4) before the stroke (frames 10-14), the take ending on the hold.
    v, pos = stroke(4, [twitch], 5, MAIN, 20)
    start, rise_end, hold_end, end = sg._open_phases(v, pos, 2, len(v) - 1, 0, CONFIG, noise, False)
    assert start == (3 if counts else 9)
    assert (rise_end, hold_end, end) == (15, len(v) - 1, len(v) - 1)


def test_an_open_rise_walks_back_over_a_wobble_to_half_a_percent_of_its_peak_or_the_bound():
    v, pos = stroke(1, [0.005, 0.03, 0.02], MAIN, 20)  # under the threshold from frame 3 back: to 0.01 m/s
    assert sg._open_phases(v, pos, 0, len(v) - 1, 0, CONFIG, 0.0, False)[0] == 1
    assert sg._open_phases(v, pos, 2, len(v) - 1, 2, CONFIG, 0.0, False)[0] == 2
    # A take that begins mid-movement starts at its first frame, wherever the speed's foot is.
    assert sg._open_phases(v, pos, 0, len(v) - 1, 0, CONFIG, 0.0, True)[0] == 0


def test_an_open_rise_walks_to_half_a_percent_of_its_own_strokes_peak_not_the_next_ones():
    # A slow first stroke (0.5 m/s, frame 2) whose foot (frame 3) a fast one follows: the walk back goes to
    # 0.0025 m/s, past 0.005 m/s at frame 1.
    v, pos = stroke([0.0, 0.005, 0.5, 0.0, 3.0, 1.0, 0.2], 10)
    assert sg._open_phases(v, pos, 0, len(v) - 1, 0, CONFIG, 0.0, False)[0] == 0


def test_a_take_cut_at_both_ends_on_its_rise_and_its_hold_starts_at_its_first_frame():
    v, _ = stroke(1, [0.005, 0.03, 0.02], MAIN, 20)
    assert phases(1, [0.005, 0.03, 0.02], MAIN, 20, lo=0, hi=len(v) - 1, open_start=True, open_end=True)[0] == 0


def test_an_open_rise_that_the_take_ends_on_its_first_frame_over_the_threshold():
    v, pos = stroke(10, [0.5])
    assert sg._open_phases(v, pos, 0, 10, 0, CONFIG, 0.0, False) == (9, 10, 10, 10)


CORRECTION = list(0.1 * np.concatenate([np.linspace(0, 1, 26)[1:], np.linspace(1, 0, 26)[1:-1]]))  # 2.5 cm


@pytest.mark.parametrize("noise", [0.0, 0.04])
def test_a_corrective_bump_extends_an_open_rise_and_a_wiggle_does_not(noise):
    # After the stroke: at rest a frame (its foot, frame 8), a sway wiggle (moves 0.1 mm), then a corrective
    # bump of 0.1 m/s that moves the hand 2.5 cm: the rise ends at the bump's foot (frame 61), not at 8.
    v, pos = stroke(3, MAIN, 1, [0.004, 0.002, 0.004], CORRECTION, 30)
    assert sg._open_phases(v, pos, 0, len(v) - 1, 0, CONFIG, noise, False)[1] == 61


def test_corrections_extend_the_rise_bump_by_bump_until_one_moves_the_hand_too_little():
    # The main stroke's foot at frame 8, then two corrective bumps of 2.5 cm each (feet at 58 and 112).
    v, pos = stroke(3, MAIN, 1, CORRECTION, 5, CORRECTION, 30)
    end = len(v) - 1
    assert sg._corrections(v, pos, 8, end, 0.018, 0.01, 0.05) == 112
    still = np.zeros_like(pos[0])
    assert sg._corrections(v, (still, pos[1]), 8, end, 0.018, 0.01, 0.05) == 112  # moving in one frame is enough
    assert sg._corrections(v, (still, still), 8, end, 0.018, 0.01, 0.05) == 8
    assert sg._corrections(v, pos, 8, end, 0.03, 0.01, 0.05) == 8  # 2.5 cm is under a 3 cm minimum
    moved = float(np.linalg.norm(pos[0][60] - pos[0][8]))  # the first bump's travel, to the rest after it
    assert sg._corrections(v, pos, 8, end, moved, 0.01, 0.05) == 112  # exactly the minimum is enough
    assert sg._corrections(v, pos, 8, 70, 0.018, 0.01, 0.05) == 58  # the second bump runs into the retraction
    # A bump of 1.25 cm between them is sway: the hold begins there, and the bump after it is not the rise's.
    v, pos = stroke(3, MAIN, 1, CORRECTION, 5, list(0.5 * np.array(CORRECTION)), 5, CORRECTION, 30)
    assert sg._corrections(v, pos, 8, len(v) - 1, 0.018, 0.01, 0.05) == 58


# ----- rest ------------------------------------------------------------------------------------------------------
def test_a_noisy_rest_raises_the_rest_level_by_six_robust_sds():
    near = np.tile([0.035, 0.045], 10)  # median 0.04, MAD 0.005: robust SD 1.4826 * 0.005
    disp = np.concatenate([near, [0.3, 0.4]])
    assert sg._rest_level(disp, CONFIG) == pytest.approx(0.04 + 6 * 1.4826 * 0.005)
    assert sg._rest_level(np.concatenate([np.zeros(20), [0.3]]), CONFIG) == CONFIG.rest_radius  # clean rest
    assert sg._rest_level(np.array([0.01] * 9 + [0.3]), CONFIG) == CONFIG.rest_radius  # too few rest frames
    ten = np.concatenate([np.tile([0.035, 0.045], 5), [0.3]])  # ten frames near rest are enough
    assert sg._rest_level(ten, CONFIG) == pytest.approx(0.04 + 6 * 1.4826 * 0.005)
    # A frame at exactly the rest radius is not near it: nine near frames, too few.
    assert sg._rest_level(np.array([0.03] * 5 + [0.04] * 4 + [0.05, 0.3]), CONFIG) == CONFIG.rest_radius


def test_only_long_runs_near_rest_or_runs_at_the_track_ends_are_rest():
    near = np.array([1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1, 1, 1, 1, 1, 0, 1], bool)
    rest = sg._at_rest(near, 5)
    # The 2-frame run at the start and the 1-frame run at the end touch the track's ends; the 2-frame run in the
    # middle is a path through the rest position (too short); the 5-frame run is a rest.
    assert np.flatnonzero(rest).tolist() == [0, 1, 11, 12, 13, 14, 15, 17]


def test_the_rest_speed_is_the_median_speed_at_rest_given_ten_rest_frames():
    v = np.array([0.02] * 6 + [0.01] * 5 + [2.0])
    rest = np.array([True] * 11 + [False])
    assert sg._rest_speed(v, rest) == 0.02
    short = rest.copy()
    short[:2] = False  # nine rest frames: too few to measure the noise
    assert sg._rest_speed(v, short) == 0.0
    short[1] = True  # ten are enough
    assert sg._rest_speed(v, short) == 0.015


# ----- peaks and extents -----------------------------------------------------------------------------------------
def test_peaks_merge_unless_the_hand_comes_most_of_the_way_back_between_them():
    d = np.array([0.0, 1.0, 0.8, 1.0, 0.0])
    # The valley between the peaks is 0.8 of them: one movement (the first of equal peaks is kept), although
    # the hand falls right after the second peak: only the frames between the two count.
    assert sg._merge_peaks(d, np.array([1, 3]), CONFIG).tolist() == [1]
    d2 = np.array([0.0, 0.7, 0.6, 1.0, 0.0])
    assert sg._merge_peaks(d2, np.array([1, 3]), CONFIG).tolist() == [3]  # the higher peak is kept
    d3 = np.array([0.0, 1.0, 0.2, 1.0, 0.0])
    assert sg._merge_peaks(d3, np.array([1, 3]), CONFIG).tolist() == [1, 3]  # back most of the way: two
    # At exactly half the lower peak the hand has come most of the way back: two.
    assert sg._merge_peaks(np.array([0.0, 1.0, 0.5, 1.0, 0.0]), np.array([1, 3]), CONFIG).tolist() == [1, 3]
    # Low peaks (under 0.2 m): the valley must also be within min_prominence of the lower peak to merge.
    assert sg._merge_peaks(np.array([0.0, 0.18, 0.085, 0.18, 0.0]), np.array([1, 3]), CONFIG).tolist() == [1]
    # After a merge the next peak is still looked at.
    d4 = np.array([0.0, 1.0, 0.8, 1.0, 0.0, 1.0, 0.0])
    assert sg._merge_peaks(d4, np.array([1, 3, 5]), CONFIG).tolist() == [1, 5]
    none = sg._merge_peaks(d, np.array([], int), CONFIG)
    assert d[none].size == 0  # frame indices, usable as such even when there are none


def test_peaks_without_rest_between_them_split_at_the_displacement_valley():
    d = np.array([0.0, 0.0, 0.5, 1.0, 0.5, 0.2, 0.6, 0.9, 0.4, 0.0, 0.0])
    rest = np.array([1, 1, 0, 0, 0, 0, 0, 0, 0, 1, 1], bool)
    assert sg._extents(d, np.array([3, 7]), rest) == [(1, 5), (5, 9)]
    assert sg._extents(d, np.array([3]), rest) == [(1, 9)]
    # Three peaks, no rest between: each boundary is the valley between the two peaks, wherever it lies.
    d3 = np.array([0.0, 0.5, 1.0, 0.8, 0.5, 0.9, 0.3, 0.8, 0.4, 0.0])
    assert sg._extents(d3, np.array([2, 5, 7]), d3 == 0) == [(0, 4), (4, 6), (6, 9)]
    never = np.zeros(len(d), bool)
    assert sg._extents(d, np.array([3, 7]), never) == [(None, 5), (5, None)]


def test_a_trunk_led_excursion_without_an_arm_peak_is_a_movement():
    # Three excursions from rest: one with an arm peak (frame 3), one that the trunk does (displacement 0.09 m,
    # over min_arm_peak but under min_peak, with 0.3 m of outer travel), and one as high whose hand does not
    # travel in the outer frame (the idle hand: no movement).
    d = np.array([0, 0.1, 0.2, 0.3, 0.1, 0, 0.03, 0.09, 0.05, 0, 0, 0.04, 0.09, 0.04, 0])
    at_rest = d == 0
    pos = np.zeros((len(d), 3))
    pos[6:9, 0] = [0.1, 0.3, 0.2]
    pos[11:14, 0] = [0.02, 0.05, 0.02]
    assert sg._trunk_peaks(d, np.array([3]), at_rest, pos, CONFIG).tolist() == [3, 7]


def test_a_trunk_led_excursion_travels_from_where_the_hand_was_at_rest():
    # Excursions at frames 0-3 (from the track's first frame), 6-9, 12-14 and 17-19; travel along x.
    d = np.array([0.08, 0.08, 0.08, 0.08, 0, 0, 0.05, 0.09, 0.09, 0.09, 0, 0, 0.06, 0.06, 0.06, 0, 0, 0.07, 0.07, 0.07,
                  0])
    at_rest = d == 0
    x = np.zeros(len(d))
    x[:4] = [0.0, 0.05, 0.16, 0.1]  # 0.16 m from frame 0 (0.11 from frame 1)
    x[4:10] = [0.02, 0.0, 0.02, 0.05, 0.16, 0.1]  # 0.16 m from frame 5, where it was at rest (0.14 from 4)
    x[12:15] = [0.2, 0.3, 0.2]  # travels far, but 0.06 m is exactly min_arm_peak: over it
    x[17:20] = [0.05, 0.15, 0.1]  # exactly min_peak of travel: enough
    pos = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    assert sg._trunk_peaks(d, np.array([], int), at_rest, pos, CONFIG).tolist() == [0, 7, 12, 17]
    # An excursion under min_arm_peak (frames 6-9 at 0.05 m) is none, and the ones after it are still looked at.
    low = np.where((np.arange(len(d)) >= 6) & (np.arange(len(d)) <= 9), 0.05, d)
    assert sg._trunk_peaks(low, np.array([], int), at_rest, pos, CONFIG).tolist() == [0, 12, 17]


def test_runs_below_the_threshold_are_taken_inside_the_window_only():
    v = np.array([1.0, 0.0, 1.0, 0.0, 0.0])
    assert sg._runs_below(v, 0.5, 0, 2) == [(1, 1)]
    assert sg._runs_below(v, 0.5, 1, 3) == [(1, 1), (3, 3)]
    assert sg._runs_below(np.array([1.0, 0.5, 1.0]), 0.5, 0, 2) == []  # at the threshold is not below it


# ----- markers ---------------------------------------------------------------------------------------------------
#: A thorax leaning 15 deg forward, turned to face +y, at (1, 2, 1.3) in the lab; marker offsets in its own frame
#: (x forward, z up), not symmetric: the front-back axis is x, the upper-lower one tilts off z until made normal to x.
LEAN, YAW = np.radians(15.0), np.radians(90.0)
THORAX_ROT = np.array([[np.cos(YAW), -np.sin(YAW), 0], [np.sin(YAW), np.cos(YAW), 0], [0, 0, 1]]) @ np.array(
    [[np.cos(LEAN), 0, np.sin(LEAN)], [0, 1, 0], [-np.sin(LEAN), 0, np.cos(LEAN)]])
THORAX_AT = np.array([1.0, 2.0, 1.3])
THORAX_LOCAL = {"CLAV": [0.10, 0, 0.12], "STRN": [0.14, 0, -0.08], "C7": [-0.10, 0, 0.14], "T10": [-0.12, 0, -0.10]}


def thorax_take(hand_local: np.ndarray) -> MarkerTake:
    """The thorax above, still, with the right wrist pair (RWRA/RWRB, 4 cm apart) at ``hand_local`` (T, 3) in its
    frame, and a left finger marker that never moves."""
    n = len(hand_local)
    lab = lambda local: THORAX_AT + np.asarray(local, float) @ THORAX_ROT.T  # noqa: E731
    marks = {k: np.tile(lab(v), (n, 1)) for k, v in THORAX_LOCAL.items()}
    marks |= {"RWRA": lab(hand_local + [0, 0.02, 0]), "RWRB": lab(hand_local - [0, 0.02, 0]),
              "LFIN": np.tile(lab([0.0, 0.2, -0.5]), (n, 1))}
    return MarkerTake(RATE, list(marks), np.stack(list(marks.values()), axis=1))


def test_the_thorax_frame_is_the_chests_and_hand_tracks_are_taken_in_it():
    hand = np.array([[0.0, -0.2, -0.5], [0.3, -0.2, 0.0], [0.5, -0.1, 0.1]])
    take = thorax_take(hand)
    origin, rot = sg.thorax_frame(take)
    np.testing.assert_allclose(origin, np.tile(THORAX_AT + np.mean(list(THORAX_LOCAL.values()), 0) @ THORAX_ROT.T,
                                               (3, 1)), atol=1e-12)
    np.testing.assert_allclose(rot, np.tile(THORAX_ROT, (3, 1, 1)), atol=1e-12)  # columns: forward, left, up
    tracks = sg.marker_hand_tracks(take)
    centre = np.mean(list(THORAX_LOCAL.values()), 0)
    np.testing.assert_allclose(tracks["right"], hand - centre, atol=1e-12)  # the wrist pair's centre
    np.testing.assert_allclose(tracks["left"], np.tile([0.0, 0.2, -0.5] - centre, (3, 1)), atol=1e-12)
    world = sg.marker_hand_tracks(take, frame="world")
    np.testing.assert_allclose(world["right"], THORAX_AT + hand @ THORAX_ROT.T, atol=1e-12)
    # Markers named by the user replace the defaults: RWRB alone.
    named = sg.marker_hand_tracks(take, {"right": ["RWRB"]}, frame="world")
    np.testing.assert_allclose(named["right"], THORAX_AT + (hand - [0, 0.02, 0]) @ THORAX_ROT.T, atol=1e-12)


def test_unsided_hand_markers_stand_for_the_dominant_arm():
    assert sg.choose_hand_markers(["Hand", "HMD"]) == {"right": ["Hand"]}
    assert sg.choose_hand_markers(["Hand", "HMD"], dominant="left") == {"left": ["Hand"]}


def test_a_frame_missing_from_the_outer_track_is_a_gap_in_both():
    track = np.zeros((40, 3))
    outer = np.zeros((40, 3))
    outer[10:13] = np.nan
    sig = sg.hand_signals(track, RATE, "right", CONFIG, outer)
    assert np.flatnonzero(np.isnan(sig.displacement)).tolist() == [10, 11, 12]
    assert np.flatnonzero(np.isnan(sig.body_positions[:, 0])).tolist() == [10, 11, 12]
    assert np.nanmax(np.abs(sig.body_positions)) == 0.0 and np.nanmax(np.abs(sig.positions)) == 0.0
    np.testing.assert_array_equal(sig.rest, [0.0, 0.0, 0.0])
    alone = sg.hand_signals(track + [1.0, 2.0, 3.0], RATE, "right", CONFIG)  # no outer track: the track itself
    np.testing.assert_array_equal(alone.positions, alone.body_positions)
    np.testing.assert_allclose(alone.rest, [1.0, 2.0, 3.0])
    never = sg.hand_signals(np.full((40, 3), np.nan), RATE, "right", CONFIG)  # never seen: rest at the origin
    np.testing.assert_array_equal(never.rest, np.zeros(3))
    assert np.isnan(never.displacement).all()


# ----- whole takes from hand-made tracks --------------------------------------------------------------------------
def reach_track(duration: float, m, rest=(0.2, -0.2, 0.8), reach=(0.5, 0.0, 0.3)) -> np.ndarray:
    """A wrist track (T, 3) at RATE: at ``rest`` except for the movement ``m`` (min-jerk out by ``reach``,
    hold, min-jerk back)."""
    from analysis_fixtures import movement_weights

    t = np.arange(int(round(duration * RATE)) + 1) / RATE
    return np.asarray(rest) + movement_weights(t, m)[:, None] * np.asarray(reach)


def test_marker_segmentation_follows_the_named_markers_with_the_given_config_and_targets():
    from deixis.motion.clip import Movement, Target

    truth = Movement("right", 0.5, 1.2, 1.8, 2.5)
    finger = reach_track(3.0, truth)
    still = np.tile([0.2, -0.2, 0.8], (len(finger), 1))  # RWRA, the default hand marker, lies on the table
    take = MarkerTake(RATE, ["RWRA", "RFIN"], np.stack([still, finger], axis=1))
    targets = [Target("t1", [1.0, -0.2, 1.2], 0.0)]
    seg = sg.segment_markers(take, {"right": ["RFIN"]}, targets=targets)
    (m,) = seg.movements
    assert (m.hand, m.target_id) == ("right", "t1")
    assert abs(m.start - truth.start) < 0.1 and abs(m.end - truth.end) < 0.1
    assert np.nanmax(seg.signals["right"].speed) > 1.0  # the boundaries' speed is the finger's too
    assert sg.segment_markers(take).movements == []  # the defaults: the still wrist marker
    assert sg.segment_markers(take, {"right": ["RFIN"]}, SegmentationConfig(min_peak=0.8)).movements == []


def test_of_two_targets_shown_at_once_a_clip_movement_takes_the_one_aimed_at_its_apex():
    from analysis_fixtures import pointing_take
    from deixis.motion.clip import Movement, Target

    # The eye is at (0.09, 0, 1.5); at the apex the right fingertip is at about (0.58, -0.20, 1.28), at rest at
    # (0.04, -0.27, 0.77). "floor" lies on the resting eye-fingertip ray, "ahead" on the apex one; listed first,
    # "floor" would be taken without the aim, or with the aim read at the take's first frame.
    floor, ahead = Target("floor", [0.0, -0.55, 0.04], 0.0), Target("ahead", [1.57, -0.60, 0.85], 0.0)
    take = pointing_take(3.0, [Movement("right", 0.5, 1.2, 2.0, 2.7)], targets=[floor, ahead])
    assert [m.target_id for m in sg.segment_clip(take).movements] == ["ahead"]


# ----- a whole movement: rise, hold, retraction -------------------------------------------------------------------
BACK = [-0.2, -0.8, -1.5, -0.8, -0.2]  # the retraction: peak 1.5 m/s


def phases(*pieces, noise=0.0, lo=2, hi=None, open_start=False, open_end=False, x0=0.0):
    """_phases on a profile of pieces (``stroke``); displacement is the distance from x = -x0."""
    v, pos = stroke(*pieces)
    d = np.abs(pos[0][:, 0] + x0)
    hi = len(v) - 3 if hi is None else hi
    return sg._phases(v, pos, d, lo, hi, 0, len(v) - 1, CONFIG, noise, open_start, open_end)


def test_a_movement_with_a_hold_has_its_four_boundaries_at_the_speed_feet():
    # Rest 0-9, rise 10-14, hold 15-24, retraction 25-29, rest.
    assert phases(10, MAIN, 10, BACK, 10) == (9, 15, 24, 30)
    assert phases(10, MAIN, 10, [-0.5], 10) == (9, 15, 24, 26)  # a retraction one frame over the threshold


@pytest.mark.parametrize("noise, twitch, counts", [(0.0, 0.06, False), (0.0, 0.1, True), (0.05, 0.15, False),
                                                   (0.05, 0.22, True), (0.15, 0.55, True)])
def test_a_movement_starts_and_ends_at_the_outermost_frames_over_the_onset_threshold(noise, twitch, counts):
    # The threshold rule of test_an_open_rise_starts_at_the_first_frame_over_the_onset_threshold, before the
    # rise (frame 4) and after the retraction (frame 35).
    start, _, _, _ = phases(4, [twitch], 5, MAIN, 10, BACK, 10, noise=noise)
    assert start == (3 if counts else 9)
    *_, end = phases(10, MAIN, 10, BACK, 5, [-twitch], 10, noise=noise)
    assert end == (36 if counts else 30)


def test_start_and_end_walk_on_to_half_a_percent_of_their_own_strokes_peak():
    # Rise peak 2 m/s: start walks to 0.01 m/s; retraction peak 1.5: end walks to 0.0075 m/s. 0.009 m/s is
    # under the first and over the second.
    start, _, _, end = phases(2, [0.009, 0.03, 0.02], MAIN, 10, BACK, [-0.02, -0.03, -0.009], 10)
    assert (start, end) == (2, 28)


def test_a_noisy_rest_stops_the_walks_at_one_and_a_half_times_the_noise():
    start, _, _, end = phases(2, [0.07, 0.08, 0.09], MAIN, 10, BACK, [-0.09, -0.08, -0.07], 10, noise=0.05)
    assert (start, end) == (2, 27)  # over 0.075 m/s from frame 3 to 26


def test_the_hold_ends_where_the_last_still_interval_does_and_a_sway_bump_does_not_end_the_rise():
    # A sway bump over the threshold in mid-hold (frames 20-22, 4 mm): two still intervals. The rise ends at the
    # main stroke's foot, the hold at the foot before the retraction.
    sway = [0.15, 0.15, 0.15]
    assert phases(10, MAIN, 5, sway, 5, BACK, 10) == (9, 15, 27, 33)


def test_a_corrective_bump_in_the_hold_belongs_to_the_rise_and_a_wiggle_does_not():
    # After the rise: a sway wiggle (0.1 mm), a corrective bump of 2.5 cm (frames 19-67), a still hold.
    for noise in (0.0, 0.04):
        assert phases(10, MAIN, 1, [0.004, 0.002, 0.004], CORRECTION, 20, BACK, 10, noise=noise)[1:3] == (68, 87)


def test_without_a_hold_the_apex_is_the_slowest_moment_where_the_hand_is_furthest_out():
    # The speed dips at frames 14, 16, 20 and 23 between rise and retraction, never under the threshold; the hand
    # moves out until frame 20 and back after it.
    assert phases(10, MAIN, [0.5, 0.3, 0.5, 0.6, 0.5], [0.2], [-0.5, -0.6], BACK, 10) == (9, 20, 20, 28)
    # One stroke out and back with no dip: the apex is where the hand is furthest out (frame 13).
    assert phases(10, [0.3, 1.0, 2.0, -1.5, -1.0, -0.3], 10) == (9, 13, 13, 16)
    # Out only: the furthest frame over the threshold (14), not the one after it; a dip one frame before the
    # last frame over it (15) is the slowest moment.
    assert phases(10, MAIN, 10)[1] == 14
    assert phases(10, MAIN, [0.2, 0.3], 10)[1] == 15


def test_a_take_that_begins_on_the_hold_has_its_rise_at_its_first_frame():
    # The hand is out 5 cm when the take begins (the retraction brings it back): start = rise_end = lo.
    got = phases(6, [-0.3, -1.0, -2.0, -1.0, -0.3, -0.05], 10, x0=0.05, lo=0, open_start=True)
    assert got == (0, 0, 5, 12)
    # A take cut while the hand is back near rest goes through the usual rules, with start at its first frame.
    assert phases(10, MAIN, 10, BACK, 10, lo=0, open_start=True)[:2] == (0, 15)


# ----- config -------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["cutoff_hz", "min_peak", "rest_radius", "min_duration", "min_arm_peak"])
def test_config_sizes_must_be_positive(name):
    with pytest.raises(sg.DeixisError, match=rf"^segmentation {name} must be positive, got 0$"):
        SegmentationConfig(**{name: 0})
    assert getattr(SegmentationConfig(**{name: 1e-3}), name) == 1e-3


@pytest.mark.parametrize("name", ["onset_fraction", "split_fraction"])
@pytest.mark.parametrize("value", [0.0, 1.0])
def test_config_fractions_must_lie_strictly_between_0_and_1(name, value):
    with pytest.raises(sg.DeixisError, match=rf"^segmentation {name} must lie in \(0, 1\), got {value}$"):
        SegmentationConfig(**{name: value})
    assert getattr(SegmentationConfig(**{name: 0.999}), name) == 0.999


def test_config_plane_error_names_the_planes():
    with pytest.raises(sg.DeixisError, match=r"^segmentation plane must be one of \('sagittal', '3d'\), got 'xy'$"):
        SegmentationConfig(plane="xy")


# ----- segment_tracks on hand-made wrist tracks ---------------------------------------------------------------------
def glides(duration: float, *moves, start=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A track (T, 3) at RATE from ``start``, each move (t0, t1, offset) a min-jerk glide by ``offset``."""
    from analysis_fixtures import min_jerk

    t = np.arange(int(round(duration * RATE)) + 1) / RATE
    out = np.tile(np.asarray(start, float), (len(t), 1))
    for t0, t1, offset in moves:
        out += min_jerk((t - t0) / (t1 - t0))[:, None] * np.asarray(offset, float)
    return out


def test_a_track_exactly_min_track_long_is_segmented_and_a_shorter_one_is_skipped():
    n = int(round(CONFIG.min_track * RATE))
    assert sg.segment_tracks({"right": np.zeros((n, 3))}, RATE).notes == []
    assert sg.segment_tracks({"right": np.zeros((n - 1, 3))}, RATE).notes == [
        "right hand track from 0.00 s is under 0.5 s between gaps; skipped"]


def test_a_movement_the_take_ends_on_starts_after_the_one_before_it():
    out, back = (0.4, 0, 0.3), (-0.4, 0, -0.3)  # a hand at rest hangs lowest
    track = glides(5.0, (0.5, 1.2, out), (1.8, 2.5, back), (3.5, 4.2, out))
    first, last = sg.segment_tracks({"right": track}, RATE).movements
    assert first.complete and abs(first.start - 0.5) < 0.05 and abs(first.end - 2.5) < 0.05
    assert last.end_censored and not last.start_censored
    assert abs(last.start - 3.5) < 0.05 and abs(last.rise_end - 4.2) < 0.05
    assert last.hold_end == last.end == 5.0


def test_a_body_frame_path_through_the_rest_position_mid_movement_is_no_rest():
    # A trunk-led movement: in the body frame the hand goes 12 cm out (under min_peak), straight back through
    # its rest position (within the 5 cm rest radius for 0.13 s, under min_rest) and 12 cm out the other way,
    # then home; in the outer frame it travels 0.5 m out and back. One movement, not two.
    a, c = np.array([0.08, 0, 0.09]), np.array([0, 0.08, 0.09])
    body = glides(4.0, (1.0, 1.4, a), (1.4, 1.5, -a), (1.5, 1.7, c), (2.8, 3.3, -c))
    outer = glides(4.0, (1.0, 1.8, (0.4, 0, 0.3)), (2.8, 3.3, (-0.4, 0, -0.3)))
    (m,) = sg.segment_tracks({"right": body}, RATE, outer={"right": outer}).movements
    assert abs(m.start - 1.0) < 0.05 and abs(m.end - 3.3) < 0.05


def test_hand_tracks_and_the_apex_aim_work_out_the_pose_when_not_given():
    from analysis_fixtures import pointing_take
    from deixis.body import humanoid
    from deixis.motion.clip import Movement, Target

    clip = pointing_take(1.0, [Movement("right", 0.2, 0.5, 0.6, 0.9)], chest_turn=-0.5)
    pose = clip.fk()
    for frame in ("chest", "root", "world"):
        for hand, track in sg.clip_hand_tracks(clip, frame=frame).items():
            np.testing.assert_array_equal(track, sg.clip_hand_tracks(clip, pose, frame)[hand])
    np.testing.assert_array_equal(sg.clip_hand_tracks(clip, frame="world")["right"],
                                  pose.body_pos[:, humanoid().body("right_wrist")])
    m, target = clip.movements[0], Target("t", [1.5, -0.6, 0.9])
    assert sg.apex_aim(clip)(m, target) == sg.apex_aim(clip, pose)(m, target)


# ----- hands and targets ------------------------------------------------------------------------------------------
def test_of_two_hands_moving_at_once_the_one_that_moved_more_counts():
    from deixis.motion.clip import Movement

    right, left = Movement("right", 1.0, 1.5, 2.0, 2.5), Movement("left", 2.0, 2.5, 3.0, 3.5)
    kept, notes = sg.resolve_hands([(right, 0.5), (left, 0.6)])
    assert kept == [left]
    assert notes == ["right hand moved (1.00-2.50 s) while the left hand pointed; counted as one movement of the "
                     "hand that moved more"]
    touching = Movement("left", 2.5, 3.0, 3.5, 4.0)  # starts as the right hand's ends: no clash
    assert sg.resolve_hands([(touching, 0.6), (right, 0.5)]) == ([right, touching], [])


def test_a_target_counts_as_shown_a_quarter_second_after_the_movement_starts():
    from deixis.motion.clip import Movement, Target

    m = [Movement("right", 1.0, 1.5, 2.0, 2.5)]
    early = Target("early", [1, 0, 1], 0.0)
    assert sg.assign_targets(m, [early, Target("late", [1, 1, 1], 1.2)])[0].target_id == "late"
    assert sg.assign_targets(m, [early, Target("late", [1, 1, 1], 1.3)])[0].target_id == "early"
    assert sg.assign_targets(m, [early, Target("late", [1, 1, 1], 1.25)])[0].target_id == "late"  # inclusive


def test_a_target_without_an_onset_counts_as_shown_at_the_start():
    from deixis.motion.clip import Movement, Target

    m = [Movement("right", 0.2, 0.5, 0.8, 1.1)]
    # Shown at 0 s, so before the movement: the target shown at 0.5 s (after it, beyond the tolerance) is not.
    assert sg.assign_targets(m, [Target("always", [1, 0, 1]), Target("later", [1, 1, 1], 0.5)])[0].target_id == "always"


# ----- signals ----------------------------------------------------------------------------------------------------
def test_finite_runs_are_half_open_index_ranges():
    assert sg.finite_runs(np.array([1, 1, 0, 1], bool)) == [(0, 2), (3, 4)]
    assert sg.finite_runs(np.array([0, 1, 1, 0, 0], bool)) == [(1, 3)]
    assert sg.finite_runs(np.zeros(3, bool)) == []


def test_the_low_pass_filter_leaves_runs_too_short_or_too_slowly_sampled_alone():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(10, 3))
    np.testing.assert_array_equal(sg.lowpass(x[:9], 100.0, 10.0), x[:9])  # 9 frames: not over filtfilt's pad
    smooth = sg.lowpass(x, 100.0, 10.0)
    assert smooth.shape == x.shape and np.abs(smooth - x).max() > 0.1
    assert np.abs(np.diff(smooth, axis=0)).sum() < np.abs(np.diff(x, axis=0)).sum()  # smoother
    np.testing.assert_array_equal(sg.lowpass(x, 20.0, 10.0), x)  # the cut-off at the Nyquist frequency: none


def test_filtered_signals_keep_gaps_and_a_lone_frame_stands_still():
    track = np.zeros((30, 3))
    track[:, 0] = np.arange(30) / 100.0  # 1 m/s along x
    track[12:14] = np.nan
    track[15] = np.nan
    track[18] = np.nan
    pos, speed = sg.filtered(track, 100.0, 10.0)
    assert np.flatnonzero(np.isnan(speed)).tolist() == [12, 13, 15, 18]
    np.testing.assert_array_equal(pos[14], track[14])  # a one-frame run
    assert speed[14] == 0.0
    np.testing.assert_allclose(speed[16:18], 1.0)  # a two-frame run: its one difference
    np.testing.assert_allclose(speed[:12], 1.0, atol=0.02)
    np.testing.assert_allclose(speed[19:], 1.0, atol=0.02)
    np.testing.assert_allclose(sg.hand_speed(track, 100.0, 10.0), speed)


def test_the_rest_position_is_the_median_of_the_frames_near_the_lowest():
    z = np.array([1.0] * 3 + [1.02] * 4 + [1.1] * 3)  # within 2 cm of the lowest decile (2 cm included): 7
    x = np.array([0.0] * 3 + [2.0] * 4 + [5.0] * 3)
    np.testing.assert_array_equal(sg.rest_position(np.stack([x, -x, z], axis=1)), [2.0, -2.0, 1.02])


def test_displacement_in_3d_or_in_the_sagittal_plane():
    p = np.array([[3.0, 4.0, 12.0], [0.0, 0.0, 0.0]])
    assert sg.displacement(p, np.zeros(3), "3d").tolist() == [13.0, 0.0]
    assert sg.displacement(p, np.zeros(3), "sagittal").tolist() == [np.hypot(3.0, 12.0), 0.0]
    assert sg.displacement(p + 1, np.ones(3), "3d").tolist() == [13.0, 0.0]


OUT, BACK_3D = (0.4, 0.0, 0.3), (-0.4, 0.0, -0.3)


def test_movements_cut_by_the_take_are_kept_censored_or_skipped_with_a_note():
    # Two movements (0.5-2.5 s and 3.5-5.5 s); the take runs from 1.4 s (on the first hold) to 4.6 s (on the second).
    track = glides(6.0, (0.5, 1.2, OUT), (1.8, 2.5, BACK_3D), (3.5, 4.2, OUT), (4.8, 5.5, BACK_3D))[140:461]
    first, last = sg.segment_tracks({"right": track}, RATE).movements
    assert (first.start, first.rise_end, first.start_censored, first.end_censored) == (0.0, 0.0, True, False)
    assert abs(first.hold_end - 0.4) < 0.02 and abs(first.end - 1.1) < 0.02
    assert (last.hold_end, last.end, last.start_censored, last.end_censored) == (3.2, 3.2, False, True)
    assert abs(last.start - 2.1) < 0.02 and abs(last.rise_end - 2.8) < 0.02
    seg = sg.segment_tracks({"right": track}, RATE, SegmentationConfig(censored=False))
    assert seg.movements == []
    assert seg.notes == ["right hand movement peaking at 0.40 s is cut by the take's start; skipped",
                         "right hand movement peaking at 2.80 s is cut by the take's end; skipped"]


def test_a_movement_lasting_under_min_duration_is_skipped_with_a_note():
    # A quick movement, found lasting 0.42 s (0.49-0.91 s), then a slow one.
    track = glides(4.0, (0.5, 0.7, OUT), (0.7, 0.9, BACK_3D), (1.5, 2.2, OUT), (2.8, 3.5, BACK_3D))
    quick, slow = sg.segment_tracks({"right": track}, RATE, SegmentationConfig(min_duration=0.42)).movements
    assert (round(quick.start * RATE), round(quick.end * RATE)) == (49, 91)
    seg = sg.segment_tracks({"right": track}, RATE, SegmentationConfig(min_duration=0.43))
    assert seg.movements == [slow]
    assert seg.notes == ["right hand movement peaking at 0.70 s lasts under 0.43 s; skipped"]


def test_track_shapes_are_checked_and_a_hand_never_seen_is_left_out():
    with pytest.raises(sg.DeixisError, match=r"^right hand track must have shape \(T, 3\), got \(10, 2\)$"):
        sg.segment_tracks({"right": np.zeros((10, 2))}, RATE)
    with pytest.raises(sg.DeixisError, match=r"^left hand outer track has shape \(9, 3\), expected \(10, 3\)$"):
        sg.segment_tracks({"left": np.zeros((10, 3))}, RATE, outer={"left": np.zeros((9, 3))})
    track = glides(2.0, (0.5, 0.7, OUT), (0.7, 0.9, BACK_3D))
    seg = sg.segment_tracks({"left": np.full_like(track, np.nan), "right": track}, RATE)
    assert seg.notes == ["left hand track has a gap (NaN) from 0.00 to 2.00 s"]
    assert list(seg.signals) == ["right"] and [m.hand for m in seg.movements] == ["right"]
    outer = track.copy()
    outer[10:13] = np.nan  # missing from the outer track only
    seg = sg.segment_tracks({"right": track}, RATE, outer={"right": outer})
    assert seg.notes == ["right hand track has a gap (NaN) from 0.10 to 0.12 s",
                         "right hand track from 0.00 s is under 0.5 s between gaps; skipped"]


ON_HOLD = [-0.3, -1.0, -2.0, -1.0, -0.3, -0.05]  # a retraction from 5 cm out (the take begins on the hold)


@pytest.mark.parametrize("noise, twitch, counts", [(0.0, 0.06, False), (0.0, 0.1, True), (0.05, 0.15, False),
                                                   (0.05, 0.22, True), (0.15, 0.55, True)])
def test_a_take_that_begins_on_the_hold_ends_it_at_the_first_frame_over_the_threshold(noise, twitch, counts):
    # A twitch at frame 2 of the hold, the retraction from frame 6: the threshold rule of the rise's start.
    got = phases(2, [twitch], 3, ON_HOLD, 10, x0=0.05, lo=0, open_start=True, noise=noise)
    assert got[:3] == (0, 0, 1 if counts else 5)


def test_a_take_that_begins_on_the_hold_walks_its_end_to_half_a_percent_of_the_retractions_peak():
    # The retraction (peak 2 m/s) ends in a wobble; over 0.01 m/s until frame 14.
    assert phases(6, ON_HOLD[:-1], [-0.02, -0.03, -0.011, -0.01], 10, x0=0.05, lo=0, open_start=True)[3] == 14
    assert phases(6, ON_HOLD[:-1], [-0.02, -0.03, -0.011, -0.01], 10, x0=0.05, lo=0, open_start=True,
                  noise=0.01)[3] == 13  # 1.5 x the noise: to 0.015 m/s


def test_a_take_that_ends_on_the_hold_or_during_the_retraction():
    # On the hold (the hand still out at the take's last frame): the open rules, hold_end = end = the last frame.
    v, _ = stroke(10, MAIN, 20)
    assert phases(10, MAIN, 20, hi=len(v) - 1, open_end=True) == (9, 15, len(v) - 1, len(v) - 1)
    # Near the end of the retraction (the hand most of the way back): the usual rules, with end the last frame.
    v, _ = stroke(10, MAIN, 10, BACK[:4])
    assert phases(10, MAIN, 10, BACK[:4], hi=len(v) - 1, open_end=True) == (9, 15, 24, len(v) - 1)
    # Begun on the hold, and ended still 2.4 cm out after a partial retraction (frames 6-9): end is the last frame.
    v, _ = stroke(6, [-0.3, -1.0, -1.0, -0.3], 10)
    got = phases(6, [-0.3, -1.0, -1.0, -0.3], 10, x0=0.05, lo=0, hi=len(v) - 1, open_start=True, open_end=True)
    assert got == (0, 0, 5, len(v) - 1)


def test_without_a_hold_a_take_cut_at_either_end_starts_or_ends_there():
    v, _ = stroke(10, [0.3, 1.0, 2.0, -1.5, -1.0, -0.3], 10)
    assert phases(10, [0.3, 1.0, 2.0, -1.5, -1.0, -0.3], 10, lo=0, open_start=True) == (0, 13, 13, 16)
    assert phases(10, [0.3, 1.0, 2.0, -1.5, -1.0, -0.3], 10, hi=len(v) - 1, open_end=True) == (9, 13, 13, len(v) - 1)


def test_which_rules_apply_is_read_from_the_displacement_over_the_whole_window():
    # The same speeds (a rise, a hold, a retraction) with made-up displacements: the take begins on the hold
    # when the first frame's displacement is over half the window's largest, its last frames included; it ends
    # on the hold when the last frame's is. Exactly half is not over it.
    v, pos = stroke(10, MAIN, 10, BACK, 10)
    hi = len(v) - 3

    def rules(d, **kw):
        return sg._phases(v, pos, np.asarray(d, float), 2, hi, 0, len(v) - 1, CONFIG, 0.0, **kw)

    usual, on_hold = (2, 15, 24, 30), (2, 2, 9, 30)  # on the hold, the rise reads as the retraction
    flat = np.full(len(v), 0.7)
    assert rules(np.r_[flat[:2], 0.6, flat[3:]], open_start=True) == on_hold
    assert rules(np.r_[flat[:2], 0.5, flat[3:hi], 1.0, flat[hi + 1:]], open_start=True) == usual  # exactly half
    assert rules(np.r_[flat[:2], 0.6, flat[3:hi - 1], 1.5, 1.5, flat[hi + 1:]], open_start=True) == usual
    assert rules(np.r_[flat[:2], 0.6, flat[3:hi + 1], 5.0, flat[hi + 2:]], open_start=True) == on_hold  # past hi
    ends_on_hold = sg._open_phases(v, pos, 2, hi, 0, CONFIG, 0.0, False)
    assert rules(np.r_[flat[:hi], 0.6, flat[hi + 1:]], open_end=True) == ends_on_hold
    assert rules(np.r_[flat[:2], 1.0, flat[3:hi], 0.5, flat[hi + 1:]], open_end=True) == (9, 15, 24, hi)
    assert rules(np.r_[flat[:hi - 1], 1.5, 0.6, flat[hi + 1:]], open_end=True) == (9, 15, 24, hi)
    assert rules(np.r_[flat[:hi], 0.6, 5.0, flat[hi + 2:]], open_end=True) == ends_on_hold


def test_a_take_that_begins_on_the_hold_keeps_its_frames_from_the_window_start():
    got = phases(1, 6, ON_HOLD, 10, x0=0.05, lo=1, open_start=True)
    assert got == (1, 1, 6, 13)


def test_each_walk_reads_its_own_strokes_peak_and_nothing_past_the_window():
    # A second, faster stroke (3 m/s) right after a one-frame dip (frame 10) ends the rise's own stroke: start
    # walks back to 0.5 % of the first stroke's 2 m/s (0.01 m/s, past the wobble's 0.012 at frame 2).
    assert phases(2, [0.012, 0.03, 0.02], MAIN, [0.05], [3.0, 1.0, 0.3], 10, BACK, 10)[0] == 1
    # The window ends on the retraction's last frame over the threshold (29); a faster stroke follows it. end
    # walks to 0.5 % of the retraction's own 1.5 m/s (0.0075), past 0.011 and 0.01.
    assert phases(10, MAIN, 10, BACK, [-3.0, -0.5, -0.011, -0.01], 10, hi=29)[3] == 34
    # The window ends at rest (frame 30); the movement that sets off the frame after is not this one's.
    assert phases(10, MAIN, 10, BACK, 1, [0.5, 0.5, 0.05], 10, hi=30)[3] == 30
    # The window's last frame (31) is over the threshold after a dip under it: the dip is the last still interval.
    assert phases(10, MAIN, 10, BACK, [0.05, 0.5], hi=31)[2] == 30


def test_a_movement_cut_by_a_gap_in_the_first_frame_is_skipped_not_censored():
    track = glides(6.0, (0.5, 1.2, OUT), (1.8, 2.5, BACK_3D), (3.5, 4.2, OUT), (4.8, 5.5, BACK_3D))[140:]
    track[0] = np.nan  # the hand track starts mid-hold, one frame after a gap
    seg = sg.segment_tracks({"right": track}, RATE)
    assert [m.start_censored for m in seg.movements] == [False]
    assert seg.notes[1:] == ["right hand movement peaking at 0.40 s is cut by a gap in the hand track; skipped"]
