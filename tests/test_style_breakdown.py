"""benchmarks/style_breakdown.py: its trunk yaw on hand-made poses, and its distance is the one evaluate reports."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from deixis.body import humanoid

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("style_breakdown", ROOT / "benchmarks" / "style_breakdown.py")
style_breakdown = importlib.util.module_from_spec(spec)
spec.loader.exec_module(style_breakdown)


@pytest.mark.parametrize("turn_deg", [0.0, 30.0, -75.0])
def test_the_trunk_yaw_is_the_shoulder_lines_turn_about_the_vertical(turn_deg):
    h = humanoid()
    half = np.radians(turn_deg) / 2
    quat = np.array([np.cos(half), 0.0, 0.0, np.sin(half)])  # w, x, y, z: a turn about +z
    body = h.fk(np.array([0.0, 0.0, 0.9]), quat, h.rest_pose()).body_pos
    assert style_breakdown.shoulder_yaw_deg(body, h) == pytest.approx(turn_deg, abs=1e-6)
    chest_only = h.rest_pose()
    chest_only[h.joint("chest_z")] = np.radians(20.0)  # the chest turns, the pelvis does not
    body = h.fk(np.array([0.0, 0.0, 0.9]), np.array([1.0, 0, 0, 0]), chest_only).body_pos
    assert style_breakdown.shoulder_yaw_deg(body, h) == pytest.approx(20.0, abs=1.0)


def test_its_distance_from_the_onsets_is_the_one_evaluate_reports():
    from deixis.default_data import open_dataset
    from deixis.evaluation.protocol import heldout_episodes, run_policy
    from deixis.rl.policy import load_policy

    policy = load_policy("anywhere-sphere")
    episodes = heldout_episodes(open_dataset("synthetic:sphere"), "test_sphere")[:2]
    rows = style_breakdown.breakdown(policy, episodes, hold_steps=10)
    reported = run_policy(policy, episodes).per_episode
    for row, ep in zip(rows, reported):
        assert row["style_distance_aligned_m"] == pytest.approx(ep["imitation_error_aligned_m"], rel=1e-9)
        assert 0.0 < row["pose_distance_m"] < 0.5 and set(row["pose_distance_by_body_m"]) >= {"neck"}
        assert 0.0 <= row["elbow_deg"] <= 160.0 and 0.0 <= row["reference_elbow_deg"] <= 160.0
