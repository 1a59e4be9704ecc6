"""Precision per region on generated targets: the regions, their seeded targets, the apex posture, and the
`evaluate --group-targets` outputs."""

import json
import subprocess
import sys

import numpy as np
import pytest

from deixis.errors import DeixisError
from deixis.evaluation.groups import (group_names, group_of, group_targets, grouping_for, groups_markdown,
                                      precision_by_group, trunk_tilt_deg)


@pytest.mark.parametrize("grouping", ["quadrant", "band"])
def test_every_region_gets_its_own_seeded_targets(grouping):
    pairs = group_targets(grouping, 4, seed=0)
    names = group_names(grouping)
    assert len(pairs) == 4 * len(names) == (32 if grouping == "quadrant" else 40)
    assert all(group_of(p, grouping) == name for name, p in pairs)
    again = group_targets(grouping, 4, seed=0)
    assert all(np.array_equal(a[1], b[1]) for a, b in zip(pairs, again))
    assert not np.array_equal(pairs[0][1], group_targets(grouping, 4, seed=1)[0][1])


def test_the_sphere_splits_are_read_by_band_and_the_rest_by_quadrant():
    assert grouping_for("test_sphere") == grouping_for("val_sphere") == "band"
    assert grouping_for("test360") == grouping_for("test") == "quadrant"
    with pytest.raises(DeixisError, match="between 1 and 500 per region"):
        group_targets("band", 0)


def test_trunk_tilt_reads_an_upright_rest_and_a_forward_bend():
    from deixis.body import humanoid

    h = humanoid()
    rest = h.fk(*h.standing_root(), h.rest_pose()).body_pos
    joints = h.rest_pose()
    joints[h.joint("chest_y")] = np.radians(30)
    bent = h.fk(*h.standing_root(), joints).body_pos
    assert trunk_tilt_deg(rest) < 1e-6
    # the bend is at the chest joint, 0.236 m above the pelvis, the neck 0.224 m above it
    expected = np.degrees(np.arctan2(0.224 * np.sin(np.radians(30)), 0.236 + 0.224 * np.cos(np.radians(30))))
    assert trunk_tilt_deg(bent) == pytest.approx(expected, abs=0.5)


def test_precision_by_group_summarises_every_region():
    from deixis.rl.policy import load_policy

    result = precision_by_group(load_policy("dm4"), "band", per_group=2, duration=1.0)
    data = result.to_dict()
    assert set(data["groups"]) == set(group_names("band")) and "GENERATED" in data["targets"]
    for g in data["groups"].values():
        assert g["angle_deg"]["n"] == 2 and 0.0 <= g["within_5deg"] <= 1.0 and g["trunk_tilt_deg"]["median"] >= 0


def test_each_region_is_also_read_per_pointing_hand():
    from deixis.evaluation.single import default_hand
    from deixis.rl.policy import load_policy

    result = precision_by_group(load_policy("dm4"), "band", per_group=2, duration=1.0)  # bands cross the midline
    hands = {}
    for name, target in group_targets("band", 2):
        hands.setdefault(name, []).append(default_hand(target))
    both = 0
    for name, g in result.groups.items():
        by_hand = g["angle_deg_by_hand"]
        assert {h: v["n"] for h, v in by_hand.items()} == {h: hands[name].count(h) for h in set(hands[name])}
        if len(by_hand) == 2:  # one target each: the region's median is the mean of the two hands'
            both += 1
            assert g["angle_deg"]["median"] == pytest.approx((by_hand["left"]["median"] + by_hand["right"]["median"]) / 2)
    assert both >= 1
    assert "Per pointing hand" in groups_markdown([result])


@pytest.mark.slow  # 5 s: 30 rollouts per region through the CLI
def test_evaluate_group_targets_writes_the_tables(tmp_path):
    out = tmp_path / "ev"
    run = subprocess.run([sys.executable, "-m", "deixis.cli", "evaluate", "dm4", "--group-targets", "2", "--out",
                          str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    data = json.loads((out / "groups.json").read_text())
    assert data["results"]["dm4"]["grouping"] == "quadrant" and data["results"]["dm4"]["targets_per_group"] == 2
    assert "| front_left_top |" in (out / "groups.md").read_text()
    bad = subprocess.run([sys.executable, "-m", "deixis.cli", "evaluate", "dm4", "--group-targets", "0", "--out",
                          str(tmp_path / "x")], capture_output=True, text=True)
    assert bad.returncode != 0 and "--group-targets must be between 1 and 500" in bad.stderr
    assert "Traceback" not in bad.stderr and not (tmp_path / "x").exists()


@pytest.mark.slow  # 8 s: two files of one experiment, on other targets
def test_two_files_of_one_experiment_keep_their_own_rows_and_another_seed_draws_other_targets(tmp_path):
    import shutil

    from deixis.rl.policy import policy_path

    for name in ("a.pt", "b.pt"):
        shutil.copy(policy_path("dm4"), tmp_path / name)
    out = tmp_path / "ev"
    run = subprocess.run([sys.executable, "-m", "deixis.cli", "evaluate", str(tmp_path / "a.pt"), str(tmp_path / "b.pt"),
                          "--group-targets", "2", "--group-seed", "7", "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    results = json.loads((out / "groups.json").read_text())["results"]
    assert sorted(results) == ["dm4 [a.pt]", "dm4 [b.pt]"]  # one row each, not one overwriting the other
    assert results["dm4 [a.pt]"]["seed"] == 7 and "dm4 [b.pt]: median" in (out / "groups.md").read_text()
    assert group_targets("quadrant", 2, seed=7)[0][1].tolist() != group_targets("quadrant", 2)[0][1].tolist()
