"""Evaluation over the whole space: per-quadrant results for the 360 splits and the `deixis sweep` grid."""

import json

import numpy as np
import pytest

from deixis.cli import main
from deixis.evaluation.protocol import SPACE_METRICS
from deixis.pointing import QUADRANTS

STATS = {"mean", "sd", "median", "p90", "n"}


@pytest.mark.slow
def test_evaluate_test360_writes_per_quadrant_results(tmp_path, synthetic_dataset, capsys):
    out = tmp_path / "ev"
    assert main(["evaluate", "dm4", "--dataset", str(synthetic_dataset.root), "--split", "test360",
                 "--out", str(out)]) == 0
    data = json.loads((out / "results.json").read_text())
    assert data["selection"] == "test360"
    for name in ("dm4", "ground truth"):
        entry = data["results"][name]
        assert {"mean", "sd", "n"} <= set(entry["r_max"])  # the old layout stays
        assert set(entry["per_quadrant"]) == set(QUADRANTS)
        for quad, stats in entry["per_quadrant"].items():
            assert set(stats) == set(SPACE_METRICS), quad
            for metric in stats.values():
                assert set(metric) == STATS and metric["n"] == 3
        assert set(entry["overall"]) == set(SPACE_METRICS) and entry["overall"]["angle_deg"]["n"] == 24
        assert 0 <= entry["overall"]["angle_deg"]["median"] <= 180
    assert "Per quadrant ('test360')" in (out / "tables.md").read_text()


@pytest.mark.slow
def test_evaluate_front_test_has_no_per_quadrant_block(tmp_path, synthetic_dataset, capsys):
    out = tmp_path / "ev"
    assert main(["evaluate", "dm4", "--dataset", str(synthetic_dataset.root), "--out", str(out)]) == 0
    data = json.loads((out / "results.json").read_text())
    assert "per_quadrant" not in data["results"]["dm4"] and "Per quadrant" not in (out / "tables.md").read_text()


@pytest.mark.slow
def test_sweep_writes_the_documented_layout_on_a_tiny_grid(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "dm4", "--out", str(out), "--azimuth-step", "90", "--heights", "1.3,2.2",
                 "--distances", "2,4"]) == 0
    data = json.loads((out / "sweep.json").read_text())
    assert data["policy"] == "dm4" and data["pointing_rule"] in ("forearm", "eye_fingertip")
    assert data["grid"] == {"azimuth_step_deg": 90.0, "heights_m": [1.3, 2.2], "distances_m": [2.0, 4.0]}
    assert len(data["targets"]) == 16
    for row in data["targets"]:
        assert set(row) == {"azimuth_deg", "height_m", "distance_m", "target", "hand", "angle_deg", "fell",
                            "foot_travel_m", "turn_deg", "elevation_deg", "within_recorded_elevations"}
        assert row["foot_travel_m"] >= 0 and -180 <= row["turn_deg"] <= 180
        assert row["hand"] == ("left" if row["target"][1] > 0.05 else "right")
        assert 0 <= row["angle_deg"] <= 180 and isinstance(row["fell"], bool)
    assert {r["azimuth_deg"] for r in data["targets"]} == {0.0, 90.0, 180.0, -90.0}
    inside = [r for r in data["targets"] if abs(r["azimuth_deg"]) <= 150]
    assert data["fraction_within"]["fraction"] == pytest.approx(
        sum(r["angle_deg"] <= 5 for r in inside) / len(inside))
    # dm4's four reference targets lie 24.5 deg below to 0.6 deg above the rest eye (1.5 m high): a target 1.3 m
    # high lies within them, one 2.2 m high and 2 m away (19 deg up) above them.
    lo, hi = data["recorded_elevations_deg"]
    assert lo == pytest.approx(-24.5, abs=0.1) and hi == pytest.approx(0.6, abs=0.1)
    straight = next(r for r in data["targets"] if r["azimuth_deg"] == 0 and r["height_m"] == 2.2
                    and r["distance_m"] == 2)
    assert straight["elevation_deg"] == pytest.approx(np.degrees(np.arctan2(0.7, 2.0 - 0.09)), abs=0.01)
    assert all(r["within_recorded_elevations"] == (r["height_m"] == 1.3) for r in data["targets"])
    assert data["fraction_within"]["fraction_all_azimuths"] == pytest.approx(
        np.mean([r["angle_deg"] <= 5.0 for r in data["targets"]]))
    split = data["fraction_within"]["by_recorded_elevations"]
    assert split["inside"]["n"] == split["outside"]["n"] == 6
    assert split["inside"]["fraction"] == pytest.approx(
        np.mean([r["angle_deg"] <= 5 for r in inside if r["height_m"] == 1.3]))
    assert (out / "sweep.png").stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "within 5°" in printed and "within the recorded targets' elevations (-24° to 1° from the eye)" in printed


def test_sweep_refuses_a_bad_grid(tmp_path, capsys):
    assert main(["sweep", "dm4", "--out", str(tmp_path / "s"), "--distances", "0.1"]) == 2
    assert "--distances" in capsys.readouterr().err


def test_body_motion_measures_a_step_and_a_turn():
    from deixis.body import humanoid
    from deixis.evaluation.sweep import body_motion

    h = humanoid()
    pos = np.zeros((2, 3, 15, 3))
    pos[:, :, h.body("right_hip")] = [0.0, -0.1, 0.9]
    pos[:, :, h.body("left_hip")] = [0.0, 0.1, 0.9]
    # episode 1: the right ankle steps 0.3 m back and the hips turn 90 degrees to the left
    pos[1, 2, h.body("right_ankle"), 0] = -0.3
    pos[1, 2, h.body("right_hip")] = [0.1, 0.0, 0.9]
    pos[1, 2, h.body("left_hip")] = [-0.1, 0.0, 0.9]
    travel, turn = body_motion(pos)
    assert travel == pytest.approx([0.0, 0.3]) and turn == pytest.approx([0.0, 90.0])
