"""Segmentation recovers every movement on synthetic seeds other than the default one: seeds 2 and 11 each lost
a back-bottom movement that the trunk turn does most of (a chest-frame displacement peak under ``min_peak``, a
chest-frame path that crosses the rest position mid-rise). benchmarks/segmentation_seeds.py checks seeds 0-9, 11."""

import pytest

from deixis.analysis.report import analyze_dataset
from deixis.analysis.tables import PAPER_HANDS, PAPER_TARGET_COUNTS, build_tables
from deixis.analysis.validate import BOUNDARIES, compare_with_ground_truth
from deixis.synth import generate_dataset

pytestmark = pytest.mark.slow  # each seed generates a dataset and segments it

TOL = 0.1  # s: the boundary tolerance, as deixis analyze --check counts it


@pytest.mark.parametrize("seed", [2, 11])
def test_every_movement_of_the_seed_is_found_within_tolerance(seed, tmp_path):
    ds = generate_dataset(tmp_path / f"seed{seed}", seed=seed, progress=False)
    analysis = analyze_dataset(ds, progress=False)
    check = compare_with_ground_truth(analysis, ds.ground_truth())
    assert (check["found"], check["spurious"]) == (check["true_movements"], 0) == (122, 0)
    assert all(check["boundary_error_max_s"][b] <= TOL for b in BOUNDARIES), check["boundary_error_max_s"]
    assert check["within_0.1_s"] == 1.0
    data = build_tables(analysis)
    assert data["target_counts"] == PAPER_TARGET_COUNTS
    assert data["hands"] == PAPER_HANDS
