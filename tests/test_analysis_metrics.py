"""Per-movement metrics (deixis.analysis.metrics) on a hand-made speed curve and pointing rays whose answers
are known: Table I's durations, rise times and speeds, Table II's apex precision, the profiles of Figures 1-3."""

import numpy as np
import pytest

from deixis.analysis import metrics as am
from deixis.motion.c3d import MarkerTake
from deixis.motion.clip import Movement, Target

RATE = 10.0


def rays_at(angles_deg):
    """Forearm rays along +x ending at the origin, and eye rays 0.5 m behind them, per frame; a target at +x."""
    n = len(angles_deg)
    a = np.radians(angles_deg)
    tip = np.zeros((n, 3))
    origin = -np.stack([np.cos(a), np.sin(a), np.zeros(n)], axis=1)  # the ray turns by the angle
    return {"forearm": (origin, tip), "eye_fingertip": (origin * 0.5, tip)}


TARGET = Target("t", np.array([2.0, 0.0, 0.0]))


def test_a_complete_movements_durations_speeds_and_apex_precision():
    speed = np.array([0.0, 0.1, 0.3, 0.5, 0.2, 0.0, 0.0, 0.2, 0.4, 0.1, 0.0])  # m/s at 10 Hz
    m = Movement("right", 0.1, 0.4, 0.6, 1.0)
    angles = np.array([90.0, 80.0, 60.0, 30.0, 10.0, 12.0, 14.0, 30.0, 60.0, 80.0, 90.0])
    got = am.movement_metrics("take", 3, "task", m, speed, RATE, rays_at(angles), TARGET)
    assert (got.take, got.index, got.task, got.hand, got.quadrant) == ("take", 3, "task", "right", "front_left_bottom")
    assert got.duration_s == pytest.approx(0.9) and got.rise_time_s == pytest.approx(0.3)
    assert got.peak_speed_mm_s == pytest.approx(500.0)  # over start..end, frames 1-10
    assert got.mean_speed_mm_s == pytest.approx(1e3 * np.mean([0.1, 0.3, 0.5, 0.2]))  # frames 1-4
    apex = got.apex["forearm"]  # at rise_end, frame 4: 10 degrees
    assert apex.angle_deg == pytest.approx(10.0)
    assert apex.theta_hat == pytest.approx(1 - 10 / 180)
    assert apex.reward == pytest.approx((np.exp(1 - 10 / 180) - 1) / np.e)
    assert apex.reward_normalised == pytest.approx((np.exp(1 - 10 / 180) - 1) / (np.e - 1))
    assert set(got.apex) == {"forearm", "eye_fingertip"}
    assert len(got.speed_profile) == am.PROFILE_SAMPLES == 101
    assert got.speed_profile[0] == pytest.approx(100.0) and got.speed_profile[-1] == pytest.approx(0.0)
    profile = got.precision_profile["forearm"]
    assert len(profile) == 101 and profile[0] == pytest.approx(1 - 80 / 180) and profile[-1] == pytest.approx(0.5)
    row = got.row()
    assert row["forearm_angle_deg"] == pytest.approx(10.0) and row["rise_time_s"] == pytest.approx(0.3)
    assert (row["start_s"], row["rise_end_s"], row["hold_end_s"], row["end_s"]) == (0.1, 0.4, 0.6, 1.0)
    assert row["quadrant"] == "front_left_bottom" and row["hand"] == "right" and row["index"] == 3


def test_censored_movements_have_no_duration_and_a_cut_start_no_rise():
    speed = np.array([0.4, 0.3, 0.1, 0.0, 0.0, 0.2, 0.0])
    start_cut = Movement("left", 0.0, 0.0, 0.4, 0.6, start_censored=True)
    got = am.movement_metrics("t", 0, "", start_cut, speed, RATE)
    assert got.duration_s is None and got.rise_time_s is None and got.mean_speed_mm_s is None
    assert got.peak_speed_mm_s == pytest.approx(400.0)
    assert got.apex == {} and got.precision_profile == {} and got.quadrant is None
    assert got.row()["forearm_angle_deg"] is None
    end_cut = Movement("left", 0.1, 0.2, 0.6, 0.6, end_censored=True)
    got = am.movement_metrics("t", 0, "", end_cut, speed, RATE)
    assert got.duration_s is None and got.rise_time_s == pytest.approx(0.1)
    assert got.mean_speed_mm_s == pytest.approx(1e3 * np.mean([0.3, 0.1]))


def test_a_rule_whose_markers_are_missing_at_the_apex_is_left_out():
    rays = rays_at(np.full(5, 20.0))
    origin, tip = rays["eye_fingertip"]
    origin = origin.copy()
    origin[2] = np.nan
    rays["eye_fingertip"] = (origin, tip)
    got = am.apex_precision(rays, 2, TARGET)
    assert set(got) == {"forearm"} and got["forearm"].angle_deg == pytest.approx(20.0)
    assert set(am.apex_precision(rays, 1, TARGET)) == {"forearm", "eye_fingertip"}
    m = am.movement_metrics("t", 0, "", Movement("right", 0.0, 0.2, 0.3, 0.4), np.ones(5), RATE, rays, TARGET)
    assert set(m.precision_profile) == {"forearm"}  # a NaN inside the movement: no profile for that rule


def test_frames_and_time_normalised_profiles():
    times = np.arange(6) / RATE
    assert am._frames(times, 0.1, 0.3) == slice(1, 4)
    assert am._frames(times, 0.1 + 5e-10, 0.3 - 5e-10) == slice(1, 4)  # times within 1e-9 count
    assert am._frames(times, 0.2, 0.2) == slice(2, 3)  # at least one frame
    np.testing.assert_allclose(am.time_normalised(times, times * 10, 0.1, 0.5, n=5), [1, 2, 3, 4, 5])


def test_marker_rays_use_elbow_hand_head_and_finger_markers():
    labels = ["RELB", "RFIN", "RFHD", "LFHD", "RWRA"]
    positions = np.arange(2 * 5 * 3, dtype=float).reshape(2, 5, 3)
    take = MarkerTake(RATE, labels, positions, source="x.c3d")
    hand = np.ones((2, 3))
    rays = am.marker_rays(take, "right", hand)
    np.testing.assert_array_equal(rays["forearm"][0], positions[:, 0])
    np.testing.assert_array_equal(rays["forearm"][1], hand)
    np.testing.assert_array_equal(rays["eye_fingertip"][0], positions[:, 2:4].mean(axis=1))
    np.testing.assert_array_equal(rays["eye_fingertip"][1], positions[:, 1])
    assert am.marker_rays(MarkerTake(RATE, ["RWRA"], positions[:, :1], source="x.c3d"), "right", hand) == {}


def test_the_csv_row_has_the_documented_columns():
    m = am.movement_metrics("t", 0, "task", Movement("right", 0.0, 0.2, 0.3, 0.4), np.ones(5), RATE,
                            rays_at(np.full(5, 20.0)), TARGET)
    assert list(m.row()) == [
        "take", "index", "task", "hand", "target_id", "quadrant", "start_s", "rise_end_s", "hold_end_s", "end_s",
        "start_censored", "end_censored", "duration_s", "rise_time_s", "peak_speed_mm_s", "mean_speed_mm_s",
        "peak_fraction", "stroke_time_s", "stroke_peak_fraction",
        *(f"{rule}_{key}" for rule in ("forearm", "eye_fingertip")
          for key in ("angle_deg", "theta_hat", "reward", "reward_normalised"))]


def test_frames_of_an_empty_interval_and_rays_of_missing_markers():
    times = np.arange(6) / RATE
    assert am._frames(times, 0.3, 0.1) == slice(3, 4)  # still one frame
    positions = np.zeros((2, 2, 3))
    hand = np.ones((2, 3))
    only_right = MarkerTake(RATE, ["RELB", "RFIN"], positions, source="x.c3d")
    assert am.marker_rays(only_right, "left", hand) == {}  # no markers for that hand
    assert set(am.marker_rays(only_right, "right", hand)) == {"forearm"}  # a finger but no head: no eye ray
