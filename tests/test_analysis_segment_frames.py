"""The segmenter's exact output on the hand-built takes of ``test_analysis_segment.py``: every boundary frame and
each hand's peak displacement and speeds. Those tests check that the boundaries lie within 0.1 s of the truth;
this one pins the frames themselves (the segmenter's rules as they stand, recorded at 120 Hz), so that any change
to a threshold, a walk rule or a frame, including one too small to move Tables I-II's printed digits, fails here
in seconds. Update the numbers only with a change to the method that docs/design.md records."""

import numpy as np
import pytest

from analysis_fixtures import FPS, marker_take, pointing_take
from deixis.analysis.segment import segment_clip, segment_markers
from deixis.motion.clip import Movement as M

pytestmark = pytest.mark.pinned


def takes():
    clean = pointing_take(9.0, [M("right", 1.0, 1.7, 2.7, 3.5), M("left", 4.0, 4.8, 5.5, 6.3),
                                M("right", 6.6, 7.2, 7.5, 8.2)])
    noisy = pointing_take(8.0, [M("right", 1.0, 1.6, 2.4, 3.1), M("left", 4.0, 4.9, 5.4, 6.2)], noise_m=0.005)
    noisy.root_pos[:, 0] += 0.01 * np.sin(2 * np.pi * 0.3 * noisy.times)  # the whole body sways 1 cm
    turn = pointing_take(3.5, [M("right", 0.5, 1.2, 2.0, 2.7)], chest_turn=-1.05)
    cut = pointing_take(9.0, [M("right", 0.5, 1.2, 2.0, 2.7), M("right", 3.5, 4.2, 5.0, 5.7),
                              M("left", 6.5, 7.2, 8.0, 8.7)]).slice(1.5, 7.8)
    hover = pointing_take(6.0, [M("right", 0.5, 1.3, 2.0, 2.7), M("left", 3.0, 3.8, 4.6, 5.3)], noise_m=0.002,
                          hover=0.2)
    noisy_cut = pointing_take(9.0, [M("right", 0.5, 1.2, 2.0, 2.7), M("right", 3.5, 4.2, 5.0, 5.7),
                                    M("left", 6.5, 7.2, 8.0, 8.7)], noise_m=0.008, seed=1).slice(1.5, 7.8)
    hover_start = pointing_take(6.0, [M("right", 0.5, 1.3, 2.0, 2.7), M("left", 3.0, 3.8, 4.6, 5.3)], noise_m=0.004,
                                hover=0.2).slice(1.6, 6.0)
    return {
        "hover, cut on the hold": segment_clip(hover.slice(0.0, 4.3)),
        "noisy, cut at both ends": segment_clip(noisy_cut),
        "noisy, cut at both ends, markers": segment_markers(marker_take(noisy_cut)),
        "hover, starts on the hold": segment_clip(hover_start),
        "clean clip": segment_clip(clean),
        "clean markers": segment_markers(marker_take(clean)),
        "clean markers, no thorax": segment_markers(marker_take(clean, thorax=False)),
        "noisy sway": segment_clip(noisy),
        "noisy sway markers": segment_markers(marker_take(noisy)),
        "hover": segment_clip(pointing_take(6.0, [M("right", 0.5, 1.3, 2.0, 2.7), M("left", 3.0, 3.8, 4.6, 5.3)],
                                            noise_m=0.002, hover=0.2)),
        "trunk turn clip": segment_clip(turn),
        "trunk turn markers": segment_markers(marker_take(turn)),
        "cut by the edges": segment_clip(cut),
        "edges": segment_clip(pointing_take(4.2, [M("right", 0.0, 0.7, 1.2, 1.9), M("left", 2.3, 3.0, 3.5, 4.2)])),
        "back to back": segment_clip(pointing_take(4.5, [M("left", 0.5, 1.1, 1.6, 2.2), M("left", 2.2, 2.8, 3.3, 3.9)],
                                                   noise_m=0.002)),
    }


CLEAN = [("right", 120, 204, 324, 419, False, False), ("left", 481, 576, 660, 755, False, False),
         ("right", 792, 865, 900, 984, False, False)]
#: (hand, start, rise_end, hold_end, end frames, start censored, end censored) per movement.
NOISY_CUT = [("right", 0, 0, 73, 139, True, False), ("right", 245, 318, 429, 498, False, False),
             ("left", 607, 680, 756, 756, False, True)]
FRAMES = {
    "hover, cut on the hold": [("right", 61, 157, 241, 321, False, False), ("left", 360, 456, 516, 516, False, True)],
    "noisy, cut at both ends": NOISY_CUT, "noisy, cut at both ends, markers": NOISY_CUT,
    "hover, starts on the hold": [("right", 0, 0, 50, 128, True, False), ("left", 169, 271, 366, 440, False, False)],
    "clean clip": CLEAN, "clean markers": CLEAN, "clean markers, no thorax": CLEAN,
    "noisy sway": [("right", 124, 193, 288, 367, False, False), ("left", 486, 583, 653, 738, False, False)],
    "noisy sway markers": [("right", 124, 193, 288, 367, False, False), ("left", 486, 582, 653, 738, False, False)],
    "hover": [("right", 61, 157, 241, 321, False, False), ("left", 361, 456, 549, 632, False, False)],
    "trunk turn clip": [("right", 60, 144, 240, 324, False, False)],
    "trunk turn markers": [("right", 60, 144, 240, 324, False, False)],
    "cut by the edges": [("right", 0, 0, 60, 144, True, False), ("right", 240, 324, 420, 504, False, False),
                         ("left", 600, 684, 756, 756, False, True)],
    "edges": [("right", 0, 84, 144, 228, False, False), ("left", 276, 360, 420, 504, False, False)],
    "back to back": [("left", 62, 130, 192, 262, False, False), ("left", 266, 334, 397, 465, False, False)],
}
CLEAN_SIGNALS = {"right": (0.656371, 2.208378, 2.208378), "left": (0.656278, 1.657525, 1.657525)}
EDGE_SIGNALS = {"right": (0.656312, 1.89381, 1.89381), "left": (0.656312, 1.89381, 1.89381)}
#: Per hand: peak displacement (m, body frame), peak speed in the outer frame and in the body frame (m/s).
NOISY_CUT_SIGNALS = {"right": (0.662136, 2.02517, 2.02517), "left": (0.660553, 2.044758, 2.044758)}
SIGNALS = {
    "hover, cut on the hold": {"right": (0.656896, 1.991933, 1.991933), "left": (0.658015, 2.003995, 2.003995)},
    "noisy, cut at both ends": NOISY_CUT_SIGNALS, "noisy, cut at both ends, markers": NOISY_CUT_SIGNALS,
    "hover, starts on the hold": {"right": (0.65809, 1.984012, 1.984012), "left": (0.660288, 2.023965, 2.023965)},
    "clean clip": CLEAN_SIGNALS, "clean markers": CLEAN_SIGNALS, "clean markers, no thorax": CLEAN_SIGNALS,
    "noisy sway": {"right": (0.659953, 2.271834, 2.271834), "left": (0.660453, 1.677352, 1.677352)},
    "noisy sway markers": {"right": (0.659953, 2.260931, 2.271834), "left": (0.660453, 1.678579, 1.677352)},
    "hover": {"right": (0.656988, 1.991933, 1.991933), "left": (0.658252, 2.003995, 2.003995)},
    "trunk turn clip": {"right": (0.656312, 1.739488, 1.89381), "left": (0.0, 0.740458, 0.0)},
    "trunk turn markers": {"right": (0.656312, 1.739488, 1.89381), "left": (0.0, 0.740458, 0.0)},
    "cut by the edges": EDGE_SIGNALS, "edges": EDGE_SIGNALS,
    "back to back": {"right": (0.002507, 0.069469, 0.069469), "left": (0.65717, 2.239463, 2.239463)},
}


@pytest.fixture(scope="module")
def segmentations():
    return takes()


@pytest.mark.parametrize("name", list(FRAMES))
def test_the_boundary_frames_are_the_segmenters_as_recorded(segmentations, name):
    got = [(m.hand, round(m.start * FPS), round(m.rise_end * FPS), round(m.hold_end * FPS), round(m.end * FPS),
            m.start_censored, m.end_censored) for m in segmentations[name].movements]
    assert got == FRAMES[name]


@pytest.mark.parametrize("name", list(SIGNALS))
def test_the_hand_signals_peak_as_recorded(segmentations, name):
    got = {hand: (float(np.nanmax(s.displacement)), float(np.nanmax(s.speed)), float(np.nanmax(s.body_speed)))
           for hand, s in segmentations[name].signals.items()}
    assert got == {hand: pytest.approx(v, abs=2e-6) for hand, v in SIGNALS[name].items()}


def test_a_short_track_between_two_gaps_is_skipped_with_its_notes():
    from deixis.analysis.segment import segment_markers as by_markers

    take = marker_take(pointing_take(9.5, [M("right", 1.0, 1.7, 2.5, 3.2), M("left", 4.0, 4.6, 5.2, 5.9)]))
    take.positions[int(2.0 * FPS):int(2.3 * FPS), 0] = np.nan
    take.positions[int(2.6 * FPS):int(2.9 * FPS), 0] = np.nan
    seg = by_markers(take)
    assert seg.notes == ["right hand track has a gap (NaN) from 2.00 to 2.29 s",
                         "right hand track has a gap (NaN) from 2.60 to 2.89 s",
                         "right hand movement peaking at 1.70 s is cut by a gap in the hand track; skipped",
                         "right hand track from 2.30 s is under 0.5 s between gaps; skipped",
                         "right hand movement peaking at 2.90 s is cut by a gap in the hand track; skipped"]
    assert [(m.hand, round(m.start * FPS), round(m.end * FPS)) for m in seg.movements] == [("left", 480, 708)]


def test_two_hands_at_once_count_as_the_one_that_moved_more():
    from analysis_fixtures import raised_pose

    both = pointing_take(4.0, [M("right", 1.0, 1.7, 2.5, 3.2), M("left", 1.1, 1.8, 2.4, 3.1)],
                         poses=[raised_pose("right"), raised_pose("left", flexion=0.9)])
    seg = segment_clip(both)
    assert seg.notes == ["left hand moved (1.10-3.10 s) while the right hand pointed; counted as one movement of "
                         "the hand that moved more"]
    assert [(m.hand, round(m.start * FPS), round(m.rise_end * FPS), round(m.hold_end * FPS), round(m.end * FPS))
            for m in seg.movements] == [("right", 120, 204, 300, 384)]
