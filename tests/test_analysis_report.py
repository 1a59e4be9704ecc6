"""The analysis of a whole (hand-built) dataset: metrics, tables.json, Markdown/CSV/PNG outputs, the CLI,
writing segments back into the index, and takes that are reported and skipped instead of crashing."""

import json

import numpy as np
import pytest

from analysis_fixtures import marker_take, pointing_take, raised_pose
from deixis.analysis.metrics import movement_metrics, pose_rays
from deixis.analysis.report import analyze_clip, analyze_dataset, write_report
from deixis.analysis.segment import segment_clip
from deixis.analysis.tables import build_tables
from deixis.body import humanoid
from deixis.cli import main
from deixis.dataset import Dataset
from deixis.motion.clip import Movement, Target
from deixis.pointing import QUADRANTS


def forearm_target(hand: str, pose_joints: np.ndarray, distance: float = 2.0) -> np.ndarray:
    """A target straight along the forearm of the apex pose."""
    h = humanoid()
    root_pos, root_quat = h.standing_root()
    pose = h.fk(root_pos, root_quat, pose_joints)
    elbow, wrist = h.hand_bodies(hand)
    ray = pose.body_pos[wrist] - pose.body_pos[elbow]
    return pose.body_pos[wrist] + distance * ray / np.linalg.norm(ray)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("analysis") / "ds"
    ds = Dataset.create(root, name="fixture", synthetic=True, description="hand-built test takes")
    for k in range(4):
        hand = "right" if k < 3 else "left"
        apex = raised_pose(hand, flexion=1.0 + 0.2 * k)
        move = Movement(hand, 1.0, 1.7, 2.5, 3.3, "t0")
        take = pointing_take(4.5, [move], noise_m=0.001, seed=k, poses=[apex],
                             targets=[Target("t0", forearm_target(hand, apex), 0.5)])
        ds.add_take(f"single_{k}", take, "single")
    rest_only = pointing_take(3.0, [], targets=[Target("t0", [2.0, 0.0, 1.0], 0.5)])
    ds.add_take("single_rest", rest_only, "single")
    apexes = [raised_pose("right", 1.2), raised_pose("right", 1.5, abduction=0.6)]
    two = pointing_take(6.0, [Movement("right", 0.5, 1.1, 1.8, 2.4), Movement("right", 3.0, 3.6, 4.3, 5.0)],
                        poses=apexes, targets=[Target("a", forearm_target("right", apexes[0]), 0.3),
                                               Target("b", forearm_target("right", apexes[1]), 2.8)])
    ds.add_take("selection_0", two, "selection")
    apex = raised_pose("left", 1.3)
    c3d = marker_take(pointing_take(4.5, [Movement("left", 1.0, 1.7, 2.5, 3.3)], poses=[apex]), gap=(3.8, 4.0))
    ds.add_markers("markers_0", c3d, [Target("m0", forearm_target("left", apex), 0.5)], [], task="single")
    ds.save()
    return root


def test_metrics_of_a_known_movement():
    move = Movement("right", 1.0, 1.7, 2.5, 3.3)
    take = pointing_take(4.5, [move])
    seg = segment_clip(take)
    m = movement_metrics("t", 0, "single", seg.movements[0], seg.signals["right"].speed, take.fps,
                         pose_rays(take.fk(), "right"),
                         Target("t0", forearm_target("right", raised_pose("right")), 0.5))
    assert m.duration_s == pytest.approx(2.3, abs=0.02)
    assert m.rise_time_s == pytest.approx(0.7, abs=0.02)
    # A minimum-jerk stroke in joint space: peak / mean speed close to 1.875, speeds in mm/s.
    assert 1.7 < m.peak_speed_mm_s / m.mean_speed_mm_s < 2.1
    # ... and its speed peaks half way through the rise
    assert m.peak_fraction == pytest.approx(0.5, abs=0.02) and m.stroke_time_s <= m.rise_time_s + 1e-9
    assert 500 < m.mean_speed_mm_s < 3000
    # The target lies on the forearm line at the apex: the forearm rule is exact, the eye-fingertip one is not.
    assert m.apex["forearm"].angle_deg < 1.0
    assert m.apex["forearm"].reward == pytest.approx(1 - 1 / np.e, abs=0.01)
    assert m.apex["eye_fingertip"].angle_deg > 5.0
    assert m.speed_profile.shape == (101,) and m.precision_profile["forearm"].max() > 0.99


@pytest.mark.slow
def test_tables_count_single_target_movements(dataset):
    analysis = analyze_dataset(Dataset.open(dataset), progress=False)
    data = build_tables(analysis)
    assert set(data["target_counts"]) == set(QUADRANTS)
    assert sum(data["target_counts"].values()) == 5
    assert data["hands"] == {"right": 3, "left": 2}
    assert data["movements"]["dominant"]["rise_time_s"]["n"] == 3
    assert data["movements"]["non_dominant"]["duration_s"]["n"] == 2
    assert data["movements_per_task"] == {"single": 5, "selection": 2}
    assert data["synthetic"] is True
    assert any("single_rest" in n and "no pointing movement" in n for n in data["skipped"])
    # The C3D take: found from its wrist markers, its gap reported, precision from elbow/head/finger markers.
    assert any("markers_0" in n and "gap" in n for n in data["skipped"])
    (c3d,) = analysis.metrics("single")[-1:]
    assert c3d.take == "markers_0" and c3d.rise_time_s == pytest.approx(0.7, abs=0.03)
    assert c3d.apex["forearm"].angle_deg < 1.0 and "eye_fingertip" in c3d.apex
    assert c3d.peak_fraction == pytest.approx(0.5, abs=0.05)  # an imported take gets it too


@pytest.mark.slow
def test_analyze_command_writes_everything_and_the_segments(dataset, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["analyze", str(dataset), "--out", str(out), "--write-back"]) == 0
    printed = capsys.readouterr().out
    assert "Table I" in printed and "Table II" in printed and "SYNTHETIC" in printed
    for name in ("tables.json", "report.md", "table1_target_counts.csv", "table2_movements.csv", "movements.csv",
                 "fig1_speed_profiles.png", "fig1_precision_profiles.png", "fig2_single_targets.png",
                 "fig3_two_targets.png"):
        assert (out / name).stat().st_size > 0, name
    data = json.loads((out / "tables.json").read_text())
    for group in ("both", "dominant", "non_dominant"):
        for key in ("duration_s", "rise_time_s", "peak_speed_mm_s", "mean_speed_mm_s"):
            assert set(data["movements"][group][key]) >= {"mean", "sd", "n"}
    assert data["movements"]["both"]["peak_fraction"]["n"] == 5
    assert data["movements"]["both"]["peak_fraction"]["mean"] == pytest.approx(0.5, abs=0.05)
    assert "Time to peak speed (fraction of the rise" in printed
    assert "peak_fraction" in (out / "movements.csv").read_text().splitlines()[0]
    assert "peak_fraction" in (out / "table2_movements.csv").read_text()
    ds = Dataset.open(dataset)
    assert ds.take_entry("single_0").movement_source == "segmentation"
    sel = [ds.movement_target(r).id for r in ds.movements() if r.take == "selection_0"]
    assert sel == ["a", "b"]


def test_a_take_with_a_nan_is_reported_not_fatal():
    take = pointing_take(4.5, [Movement("right", 1.0, 1.7, 2.5, 3.3)])
    result = analyze_clip("t", "single", take)
    assert len(result.metrics) == 1
    from deixis.analysis.segment import segment_tracks

    tracks = {"right": np.full((100, 3), np.nan), "left": np.zeros((100, 3))}
    seg = segment_tracks(tracks, 120.0)
    assert seg.movements == [] and any("gap" in n for n in seg.notes)


def test_write_report_without_figures(dataset, tmp_path):
    analysis = analyze_dataset(Dataset.open(dataset), progress=False)
    write_report(analysis, tmp_path, figures=False)
    assert not list(tmp_path.glob("*.png"))
    assert "Table II" in (tmp_path / "report.md").read_text()
