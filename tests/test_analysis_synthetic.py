"""The done-when checks of the analysis on the default synthetic set (generated once for this module):
movements found, none spurious, boundaries within 0.1 s of the generator's ground truth, rise-time error,
exact counts, statistics that agree with the generator's own measurements, and segments written back."""

import shutil

import numpy as np
import pytest

from deixis.analysis.report import analyze_dataset, write_back
from deixis.analysis.tables import PAPER_HANDS, PAPER_TARGET_COUNTS, build_tables
from deixis.analysis.validate import compare_with_ground_truth
from deixis.dataset import Dataset


@pytest.fixture(scope="module")
def synthetic(synthetic_dataset):
    return synthetic_dataset, analyze_dataset(synthetic_dataset, progress=False)


@pytest.mark.slow
def test_segmentation_matches_the_ground_truth(synthetic):
    ds, analysis = synthetic
    check = compare_with_ground_truth(analysis, ds.ground_truth())
    assert check["found_fraction"] >= 0.98
    assert check["spurious"] == 0
    assert check["within_0.1_s"] == 1.0, check["boundary_error_max_s"]
    assert check["rise_time_error_median_s"] < 0.05
    assert check["wrong_target"] == 0


def test_counts_are_exact(synthetic):
    ds, analysis = synthetic
    data = build_tables(analysis)
    truth = [r for r in ds.ground_truth()["movements"] if r["task"] == "single"]
    true_counts = {q: sum(r["quadrant"] == q for r in truth) for q in PAPER_TARGET_COUNTS}
    assert data["target_counts"] == true_counts == PAPER_TARGET_COUNTS
    assert data["hands"] == PAPER_HANDS
    assert data["movements"]["both"]["duration_s"]["n"] == 83


def test_statistics_agree_with_the_generators_measurements(synthetic):
    ds, analysis = synthetic
    data = build_tables(analysis)
    truth = [r for r in ds.ground_truth()["movements"] if r["task"] == "single"]
    groups = {"both": truth, "dominant": [r for r in truth if r["hand"] == "right"],
              "non_dominant": [r for r in truth if r["hand"] == "left"]}
    keys = {"duration_s": ("duration", 1.0), "rise_time_s": ("rise_time", 1.0),
            "peak_speed_mm_s": ("peak_speed", 1e3), "mean_speed_mm_s": ("mean_speed", 1e3)}
    for group, rows in groups.items():
        for ours, (theirs, scale) in keys.items():
            true_mean = scale * np.mean([r["measured"][theirs] for r in rows])
            # Our speeds are low-pass filtered (10 Hz), the generator's are not: a few per cent apart at most.
            assert data["movements"][group][ours]["mean"] == pytest.approx(true_mean, rel=0.05), (group, ours)


def test_segments_are_written_back_and_selections_survive(synthetic, tmp_path):
    ds, analysis = synthetic
    copy = tmp_path / "copy"
    shutil.copytree(ds.root, copy)
    before = Dataset.open(copy)
    sizes = {name: len(sel) for name, sel in before.selections.items()}
    write_back(before, analysis)
    after = Dataset.open(copy)
    assert {name: len(sel) for name, sel in after.selections.items()} == sizes
    assert all(after.take_entry(n).movement_source == "segmentation" for n in after.take_names())
    clip = after.selection_clips("dm4")[0]
    assert len(clip.movements) == 1 and clip.movements[0].target_id == clip.targets[0].id


@pytest.mark.slow
def test_segmentation_survives_mocap_noise(synthetic):
    # About 2 mm of white noise on each hand (arm joints jittered) and 1 cm of slow whole-body sway.
    from dataclasses import replace

    from deixis.analysis.report import Analysis, analyze_clip
    from deixis.body import humanoid

    ds, _ = synthetic
    h = humanoid()
    arm = [h.joint(f"{s}_{j}") for s in ("right", "left") for j in ("shoulder_x", "shoulder_y", "shoulder_z", "elbow")]
    rng = np.random.default_rng(0)
    takes = []
    for name in ds.take_names():
        clip = ds.load_take(name)
        joints = clip.joints.copy()
        joints[:, arm] += rng.normal(0.0, 0.001 / 0.53, size=(clip.n_frames, len(arm)))
        root = clip.root_pos + 0.01 * np.sin(2 * np.pi * 0.2 * clip.times)[:, None] * np.array([1.0, 0.5, 0.0])
        takes.append(analyze_clip(name, ds.task(name), replace(clip, joints=joints, root_pos=root)))
    check = compare_with_ground_truth(Analysis(ds.name, True, "noisy copy", "right", takes), ds.ground_truth())
    assert check["found_fraction"] == 1.0 and check["spurious"] == 0 and check["wrong_target"] == 0
    assert check["within_0.1_s"] >= 0.9
    assert check["rise_time_error_median_s"] < 0.05
