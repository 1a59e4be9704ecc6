"""Evaluation protocol: reward-curve metrics, the ground-truth row, policy rollouts from rest, the held-out
guard, the tables/JSON layout and the evaluate / point / render commands."""

import json

import numpy as np
import pytest

from deixis.body import N_JOINTS
from deixis.errors import DeixisError
from deixis.evaluation.metrics import curve_metrics, summarize
from deixis.evaluation.protocol import (
    EvalEpisode,
    check_heldout,
    ground_truth_result,
    heldout_episodes,
    reference_reward_curve,
    run_policy,
)
from deixis.evaluation.report import GROUND_TRUTH, write_tables
from deixis.pointing import pointing_reward


def test_curve_metrics_match_hand_computed_derivatives():
    dt = 0.1
    t = np.arange(6) * dt
    r = 0.5 * t**3  # r' = 1.5 t^2, r'' = 3 t, r''' = 3
    m = curve_metrics(r, dt)
    assert m["r_max"] == pytest.approx(r.max()) and m["r_min"] == 0.0 and m["r_mean"] == pytest.approx(r.mean())
    assert m["vel_r"] == pytest.approx(np.mean(np.abs(np.diff(r))) / dt)
    assert m["jerk_r"] == pytest.approx(3.0)  # third differences of a cubic are exact
    const = curve_metrics(np.full(10, 0.4), dt)
    assert const["vel_r"] == const["acc_r"] == const["jerk_r"] == 0.0
    with pytest.raises(ValueError):
        curve_metrics(np.zeros(3), dt)


def test_summarize_uses_sample_sd():
    s = summarize([{"r_max": 1.0}, {"r_max": 3.0}], ("r_max",))
    assert s["r_max"] == {"mean": 2.0, "sd": pytest.approx(np.sqrt(2.0)), "n": 2}


@pytest.fixture(scope="module")
def synthetic(synthetic_dataset):
    return synthetic_dataset


@pytest.fixture(scope="module")
def episodes(synthetic):
    return heldout_episodes(synthetic)


class RestPolicy:
    """Action 0 = the standing rest pose: a policy that never points."""

    name = "rest"
    meta: dict = {}

    def __init__(self, sim_config=None):
        self.sim_config = sim_config or {"mode": "task"}

    def act(self, obs, deterministic=True):
        return np.zeros((len(obs), N_JOINTS))


def test_heldout_episodes_are_the_test_split_with_a_peak_inside(synthetic, episodes):
    assert len(episodes) == len(synthetic.movements("test")) == 12
    for ep in episodes:
        assert ep.target[0] > 0  # front targets only
        assert 0 < ep.peak_time < ep.duration
        assert ep.steps("peak", 1 / 30) < ep.steps("full", 1 / 30)
        assert set(ep.rule_peak_times) == {"forearm", "eye_fingertip"} and ep.rule_peak_times["forearm"] == ep.peak_time
        assert ep.steps("peak", 1 / 30, "eye_fingertip") == max(4, round(ep.rule_peak_times["eye_fingertip"] * 30))


def test_ground_truth_row_peaks_where_the_recorded_pointing_apex_is(episodes):
    gt = ground_truth_result(episodes, "peak")
    assert gt.name == GROUND_TRUTH and len(gt.curves) == len(episodes)
    for ep, curve in zip(episodes, gt.curves):
        # The curve ends at its own maximum (the horizon is the ground truth's peak) and starts at rest.
        assert np.argmax(curve) == len(curve) - 1
        assert curve[0] < curve[-1]
        full = reference_reward_curve(ep.reference, ep.hand, ep.target, 1 / 30)
        assert curve[-1] == pytest.approx(full.max())
    assert 0.3 < gt.summary["r_max"]["mean"] < pointing_reward(0.0)


def test_eye_fingertip_ground_truth_reaches_the_recorded_apex_aim(episodes):
    # The recordings aim eye-fingertip (2.4 deg at the apex); the forearm reward peaks earlier, mid-rise,
    # so a horizon cut at the forearm peak would end before that aim and misjudge an eye-fingertip policy.
    gt = ground_truth_result(episodes, "peak", rule="eye_fingertip")
    assert gt.name == "ground truth (eye-fingertip rule)"
    angles = [e["angle_deg"] for e in gt.per_episode]
    assert np.median(angles) < 4.0
    for ep, curve in zip(episodes, gt.curves):
        assert np.argmax(curve) == len(curve) - 1 == ep.steps("peak", 1 / 30, "eye_fingertip")


def test_rest_policy_rollout_starts_like_the_ground_truth_and_never_points(episodes):
    gt = ground_truth_result(episodes, "peak")
    rest = run_policy(RestPolicy(), episodes, "peak")
    for gt_curve, curve in zip(gt.curves, rest.curves):
        assert len(curve) == len(gt_curve)
        assert curve[0] == pytest.approx(gt_curve[0], abs=0.02)  # same idle pose at t = 0
    assert rest.summary["fall_rate"]["mean"] == 0.0
    assert rest.summary["r_max"]["mean"] < gt.summary["r_max"]["mean"] - 0.1
    assert rest.summary["imitation_error_m"]["mean"] > 0.02  # the recorded arm moved; this one did not


def test_heldout_guard_refuses_training_targets(episodes):
    policy = RestPolicy()
    policy.meta = {"train_targets": [list(episodes[3].target)]}
    with pytest.raises(DeixisError, match="allow-train-targets"):
        check_heldout(policy, episodes, allow_train_targets=False)
    check_heldout(policy, episodes, allow_train_targets=True)
    policy.meta = {"train_targets": [[5.0, 5.0, 5.0]]}
    check_heldout(policy, episodes, allow_train_targets=False)


def test_results_json_has_the_documented_layout(tmp_path, episodes):
    gt = ground_truth_result(episodes[:4], "full")
    paths = write_tables({GROUND_TRUTH: gt.summary, "rest": gt.summary}, tmp_path, synthetic=True, horizon="full")
    data = json.loads(paths["json"].read_text())
    for name in (GROUND_TRUTH, "rest"):
        for key in ("r_max", "r_min", "r_mean", "vel_r", "acc_r", "jerk_r"):
            assert set(data["results"][name][key]) >= {"mean", "sd"}
    assert data["synthetic_data"] is True and data["paper"]["AMP-fr"]["r_max"] == {"mean": 0.58, "sd": 0.05}
    md = paths["markdown"].read_text()
    assert "SYNTHETIC" in md and "| DM-32 | paper |" in md
