"""Kinematics measured like the recordings (``deixis.evaluation.kinematics``, ``deixis.analysis.metrics``): on
hand-made arm movements whose wrist speed has a known shape, through forward kinematics, the segmenter and the
analysis metrics, as ``deixis evaluate --kinematics`` and ``deixis analyze`` measure them."""

import numpy as np
import pytest

from deixis.body import humanoid
from deixis.evaluation.kinematics import METRICS, Kinematics, clip_kinematics, kinematics_markdown
from deixis.motion.clip import MotionClip

RATE = 120.0


def min_jerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def arm_clip(stroke_s: float = 0.7, hold_s: float = 1.0, retract_s: float | None = 0.8, skew: float = 1.0,
             rate: float = RATE) -> MotionClip:
    """The right arm raised forward by a minimum-jerk swing of the shoulder (the wrist's speed has its shape),
    held, then lowered (or, with ``retract_s`` None, held to the clip's end). ``skew`` < 1 warps time so that
    the stroke is fast early and decelerates long."""
    h = humanoid()
    rest = h.rest_pose()
    shoulder = h.joint("right_shoulder_y")
    up = rest.copy()
    up[shoulder] = -np.pi / 2

    def swing(a, b, seconds):
        s = np.linspace(0, 1, int(round(seconds * rate)) + 1)[1:]
        return a + (b - a) * min_jerk(s**skew)[:, None]

    def still(q, seconds):
        return np.repeat(q[None], int(round(seconds * rate)), axis=0)

    parts = [still(rest, 0.5), swing(rest, up, stroke_s), still(up, hold_s)]
    if retract_s is not None:
        parts += [swing(up, rest, retract_s), still(rest, 0.5)]
    joints = np.vstack(parts)
    root_pos, root_quat = h.standing_root()
    n = len(joints)
    return MotionClip(rate, np.repeat(root_pos[None], n, 0), np.repeat(root_quat[None], n, 0), joints)


def kinematics_of(name, clips) -> Kinematics:
    measured = [clip_kinematics(clip, "right") for clip in clips]
    return Kinematics(name, clips[0].fps, [m[0] for m in measured], [m[1] for m in measured],
                      [m[2] for m in measured])


def test_a_minimum_jerk_stroke_peaks_half_way_and_its_profile_matches_itself():
    row, profile, trace = clip_kinematics(arm_clip(), "right")
    assert row["peak_fraction"] == pytest.approx(0.5, abs=0.02)
    assert row["rise_time_s"] == pytest.approx(0.7, abs=0.05) and row["stroke_time_s"] <= row["rise_time_s"]
    assert row["retracted"] and row["hold_s"] == pytest.approx(1.0, abs=0.1)
    assert row["retraction_s"] == pytest.approx(0.8, abs=0.1)
    # a 0.6 m forearm-and-hand swung through 90 degrees: peak speed = 1.875 * path / time
    assert 1.0 < row["peak_speed_m_s"] < 2.5 and trace.max() == pytest.approx(row["peak_speed_m_s"], rel=0.02)
    kin = kinematics_of("stroke", [arm_clip()])
    stats, info = kin.with_profile_scores(kin).summary(kin)
    assert stats["profile_r"]["mean"] == pytest.approx(1.0) and info["profile_r_of_means"] == pytest.approx(1.0)
    assert len(profile) == 101


def test_a_skewed_stroke_peaks_early_and_its_profile_differs():
    skewed, _, _ = clip_kinematics(arm_clip(skew=0.6), "right")
    assert skewed["peak_fraction"] < 0.45
    recorded = kinematics_of("recordings", [arm_clip()])
    policy = kinematics_of("skewed", [arm_clip(skew=0.6)]).with_profile_scores(recorded)
    r = policy.rows[0]["profile_r"]
    assert 0 < r < 0.97


def test_a_slower_stroke_keeps_its_shape_but_not_its_tempo():
    recorded = kinematics_of("recordings", [arm_clip()])
    slow = kinematics_of("slow", [arm_clip(stroke_s=1.2, retract_s=1.4)]).with_profile_scores(recorded)
    assert slow.rows[0]["profile_r"] > 0.99  # time-normalised: the shape is the same
    assert slow.rows[0]["rise_time_s"] > recorded.rows[0]["rise_time_s"] + 0.4
    assert slow.rows[0]["peak_speed_m_s"] < 0.7 * recorded.rows[0]["peak_speed_m_s"]


def test_a_policy_that_never_retracts_has_no_hold_or_retraction_and_says_so():
    recorded = kinematics_of("recordings", [arm_clip(), arm_clip(stroke_s=0.9)])
    held = kinematics_of("held", [arm_clip(retract_s=None, hold_s=2.0), arm_clip(stroke_s=0.9)])
    held.with_profile_scores(recorded)
    stats, info = held.summary(recorded)
    assert set(stats) == set(METRICS)
    assert all(set(s) == {"mean", "sd", "median", "p90", "n"} for s in stats.values())
    assert info["retracted"] == 1 and info["episodes"] == 2 and info["movements_found"] == 2
    assert stats["hold_s"]["n"] == stats["retraction_s"]["n"] == stats["duration_s"]["n"] == 1
    assert stats["rise_time_s"]["n"] == 2 and np.isfinite(stats["peak_fraction"]["mean"])
    never = kinematics_of("never", [arm_clip(retract_s=None, hold_s=2.0)])
    never_stats, never_info = never.with_profile_scores(recorded).summary(recorded)
    assert never_stats["retraction_s"] == {"mean": None, "sd": None, "median": None, "p90": None, "n": 0}
    still = Kinematics("still", 30.0, [None], [None], [None])  # a policy that never moves: nothing found
    still_stats, still_info = still.with_profile_scores(recorded).summary(recorded)
    assert still_info["movements_found"] == 0 and still_info["profile_r_of_means"] is None
    assert all(s["n"] == 0 for s in still_stats.values())
    table = kinematics_markdown({"recordings": recorded.summary(recorded), "held": (stats, info),
                                 "never": (never_stats, never_info), "still": (still_stats, still_info)},
                                "test", synthetic=True)
    assert "no retraction in 1 of 2" in table and "no retraction in any" in table
    assert "| never | 120 | 1 of 1 |" in table and "| still | 30 | 0 of 1 | – |" in table
    assert "nan" not in table.lower()
    assert "paper, Table II" in table and "0.71 ± 0.31" in table  # the paper's rise time, from its one source


def test_at_the_policies_rate_the_stroke_keeps_its_time_and_the_rise_reads_late():
    """What 30 Hz does to the same stroke (docs/design.md D31): the stroke time and the peak stay, while the
    segmenter's rise end walks on over the low-pass filter's tail into a perfectly still hold, 4 frames late."""
    fine, _, _ = clip_kinematics(arm_clip(), "right")
    coarse, _, _ = clip_kinematics(arm_clip(rate=30.0), "right")
    assert coarse["stroke_time_s"] == pytest.approx(fine["stroke_time_s"], abs=0.04)
    assert coarse["peak_speed_m_s"] == pytest.approx(fine["peak_speed_m_s"], rel=0.03)
    assert coarse["stroke_peak_fraction"] == pytest.approx(0.5, abs=0.05)
    assert 0.08 < coarse["rise_time_s"] - fine["rise_time_s"] < 0.2
