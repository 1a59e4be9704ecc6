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
    v = np.array([0.0, 0.004, 0.02, 0.2, 1.0, 2.0])
    assert sg._foot_backward(v, 5, 0.5, 0, low=0.01) == 1
    assert sg._foot_backward(v, 5, 0.5, 3, low=0.01) == 3


def test_a_forward_walk_stops_at_the_low_level_or_at_its_bound():
    v = np.array([2.0, 1.0, 0.5, 0.3, 0.05, 0.0])
    assert sg._foot_forward(v, 0, 1.5, 5, low=0.1) == 4  # the first frame at or under 0.1
    assert sg._foot_forward(v, 0, 1.5, 3, low=0.1) == 3  # still above it at the bound: the bound
    assert sg._foot_forward(v, 0, 1.5, 5) == 5  # no low: on while it keeps falling
    assert sg._foot_forward(v, 0, 1.5, 4) == 4


# ----- rest ------------------------------------------------------------------------------------------------------
def test_a_noisy_rest_raises_the_rest_level_by_six_robust_sds():
    near = np.tile([0.035, 0.045], 10)  # median 0.04, MAD 0.005: robust SD 1.4826 * 0.005
    disp = np.concatenate([near, [0.3, 0.4]])
    assert sg._rest_level(disp, CONFIG) == pytest.approx(0.04 + 6 * 1.4826 * 0.005)
    assert sg._rest_level(np.concatenate([np.zeros(20), [0.3]]), CONFIG) == CONFIG.rest_radius  # clean rest
    assert sg._rest_level(np.array([0.01] * 9 + [0.3]), CONFIG) == CONFIG.rest_radius  # too few rest frames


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
    none = sg._merge_peaks(d, np.array([], int), CONFIG)
    assert d[none].size == 0  # frame indices, usable as such even when there are none


def test_peaks_without_rest_between_them_split_at_the_displacement_valley():
    d = np.array([0.0, 0.0, 0.5, 1.0, 0.5, 0.2, 0.6, 0.9, 0.4, 0.0, 0.0])
    rest = np.array([1, 1, 0, 0, 0, 0, 0, 0, 0, 1, 1], bool)
    assert sg._extents(d, np.array([3, 7]), rest) == [(1, 5), (5, 9)]
    assert sg._extents(d, np.array([3]), rest) == [(1, 9)]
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


def test_runs_below_the_threshold_are_taken_inside_the_window_only():
    v = np.array([1.0, 0.0, 1.0, 0.0, 0.0])
    assert sg._runs_below(v, 0.5, 0, 2) == [(1, 1)]
    assert sg._runs_below(v, 0.5, 1, 3) == [(1, 1), (3, 3)]


# ----- markers ---------------------------------------------------------------------------------------------------
def test_the_thorax_frame_faces_from_the_back_markers_to_the_front_ones():
    # An actor facing +y (turned 90 deg left): CLAV/STRN in front, C7/T10 behind, CLAV/C7 above STRN/T10.
    marks = {"CLAV": [0, 0.1, 1.45], "STRN": [0, 0.1, 1.3], "C7": [0, -0.1, 1.45], "T10": [0, -0.1, 1.3]}
    take = MarkerTake(RATE, list(marks), np.array([list(marks.values())] * 3, float))
    origin, rot = sg.thorax_frame(take)
    np.testing.assert_allclose(origin[0], [0, 0, 1.375])
    np.testing.assert_allclose(rot[0], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)  # columns: fwd, left, up


def test_unsided_hand_markers_stand_for_the_dominant_arm():
    assert sg.choose_hand_markers(["Hand", "HMD"]) == {"right": ["Hand"]}
    assert sg.choose_hand_markers(["Hand", "HMD"], dominant="left") == {"left": ["Hand"]}


def test_marker_hand_tracks_choose_the_default_markers_themselves():
    t = np.arange(4)[:, None]
    labels = ["RWRA", "RWRB", "LFIN"]
    take = MarkerTake(RATE, labels, np.stack([t * [1, 0, 0], t * [1, 0, 0] + [0, 0.04, 0], t * [0, 1, 0]], 1))
    tracks = sg.marker_hand_tracks(take, frame="world")
    np.testing.assert_allclose(tracks["right"], t * [1, 0, 0] + [0, 0.02, 0])  # the wrist pair's centre
    np.testing.assert_allclose(tracks["left"], t * [0, 1, 0])  # no wrist marker: the finger


def test_a_frame_missing_from_the_outer_track_is_a_gap_in_both():
    track = np.zeros((40, 3))
    outer = np.zeros((40, 3))
    outer[10:13] = np.nan
    sig = sg.hand_signals(track, RATE, "right", CONFIG, outer)
    assert np.flatnonzero(np.isnan(sig.displacement)).tolist() == [10, 11, 12]
    assert np.flatnonzero(np.isnan(sig.body_positions[:, 0])).tolist() == [10, 11, 12]
