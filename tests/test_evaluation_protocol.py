"""The evaluation protocol's pieces (deixis.evaluation.protocol) on hand-made inputs whose answer is known: the
held-out guard and its labels, the horizons, onsets, aligned distances, best moments and per-quadrant stats that
Tables III-IV and the evaluation's results.json print. Fast: no synthetic dataset is generated (the episodes
come from the shipped copy)."""

import numpy as np
import pytest

from deixis.default_data import default_dataset
from deixis.errors import DeixisError
from deixis.evaluation import protocol as pr


class Recorded:
    """A policy as evaluation sees one (``protocol.Policy``): a name, its training record, no actions needed."""

    def __init__(self, meta=None, sim=None, name="p"):
        self.name = name
        self.meta = {**(meta or {}), "sim_config": sim or {}}
        self.sim_config = self.meta["sim_config"]


@pytest.fixture(scope="module")
def episodes():
    return pr.heldout_episodes(default_dataset(progress=False))


def at(*targets, hand="right"):
    """Episodes with these targets and nothing else (for the guard and the per-quadrant stats)."""
    return [pr.EvalEpisode(f"t{i}", np.asarray(t, float), hand, None, peak_time=1.0) for i, t in enumerate(targets)]


RECORD = {"target_source": "clip", "target_region": [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]], "target_jitter": 0.0}


def test_control_steps_and_horizons():
    assert pr.control_steps(0.05) == 4 and pr.control_steps(0.5) == 15 and pr.control_steps(2.0) == 60
    ep = pr.EvalEpisode("e", np.zeros(3), "right", None, peak_time=1.0, rule_peak_times={"eye_fingertip": 1.5})
    dt = 1.0 / 30
    assert ep.steps("peak", dt) == 30
    assert ep.steps("peak", dt, "eye_fingertip") == 45
    assert ep.steps("peak", dt, "other") == 30  # a rule without its own peak uses the forearm one
    short = pr.EvalEpisode("e", np.zeros(3), "right", None, peak_time=0.01)
    assert short.steps("peak", dt) == 4


def test_the_held_out_episodes_are_the_test_split_and_peak_inside_their_clip(episodes):
    assert len(episodes) == 12
    for ep in episodes:
        assert ep.label.endswith(f"({ep.hand})") and "#" in ep.label
        assert 0 < ep.peak_time <= ep.duration
        assert set(ep.rule_peak_times) == {"forearm", "eye_fingertip"}
        assert ep.rule_peak_times["forearm"] == ep.peak_time
        assert ep.steps("full", 1 / 30) == max(4, round(ep.duration * 30))


def test_heldout_status_trained_on_region_jitter_space_never_seen_and_unknown():
    eps = at([0.5, 0.5, 0.5], [0.505, 0.5, 0.5], [2.0, 0.0, 1.0], [3.0, 3.0, 3.0])
    trained = Recorded({"train_targets": [[0.5, 0.5, 0.5]]}, RECORD)
    s = pr.heldout_status(trained, eps)
    assert s.per_episode == [pr.TRAINED_ON, pr.TRAINED_ON, pr.NEVER_SEEN, pr.NEVER_SEEN]  # within 1 cm: the same
    assert s.label() == "2 never seen, 2 trained on" and s.reason == ""
    assert s.to_dict() == {"status": s.label(), "counts": {pr.NEVER_SEEN: 2, pr.TRAINED_ON: 2},
                           "per_episode": s.per_episode}
    region = Recorded({"train_targets": []}, {**RECORD, "target_source": "region"})
    assert pr.heldout_status(region, eps).per_episode == [pr.IN_REGION, pr.IN_REGION, pr.NEVER_SEEN, pr.NEVER_SEEN]
    jitter = Recorded({"train_targets": [[2.0, 0.1, 1.0]]}, {**RECORD, "target_jitter": 0.2})
    assert pr.heldout_status(jitter, eps).per_episode[2] == pr.IN_REGION  # 0.1 m off, inside the 0.2 m cube
    tight = Recorded({"train_targets": [[2.0, 0.1, 1.0]]}, {**RECORD, "target_jitter": 0.19})
    assert pr.heldout_status(tight, eps).per_episode[2] == pr.NEVER_SEEN
    space = Recorded({"train_targets": []}, {**RECORD, "target_source": "space", "target_distance": [1.5, 2.5]})
    assert pr.heldout_status(space, eps).per_episode == [pr.NEVER_SEEN, pr.NEVER_SEEN, pr.IN_REGION, pr.NEVER_SEEN]
    bare = Recorded({"train_targets": [[0.5, 0.5, 0.5]]}, {"target_source": "clip"})
    s = pr.heldout_status(bare, eps)
    assert s.per_episode == [pr.TRAINED_ON, pr.TRAINED_ON, pr.UNKNOWN, pr.UNKNOWN]
    assert s.reason == "no training record: target_region, target_jitter missing"
    assert s.label() == "2 trained on, 2 unknown (no training record: target_region, target_jitter missing)"
    assert s.to_dict()["reason"] == s.reason
    none = pr.heldout_status(Recorded(), eps[:1])
    assert none.reason == "no training record: train_targets, target_source, target_region, target_jitter missing"
    assert pr.train_targets(Recorded()).shape == (0, 3)


def test_the_guard_refuses_training_targets_naming_three():
    eps = at(*([[0.5, 0.5, 0.5]] * 4), [3.0, 3.0, 3.0])
    policy = Recorded({"train_targets": [[0.5, 0.5, 0.5]]}, RECORD, name="dm")
    with pytest.raises(DeixisError, match=r"^policy 'dm' was trained on 4 of the evaluation targets \(t0, t1, t2, "
                                          r"\.\.\.\); evaluate on held-out targets, or pass --allow-train-targets$"):
        pr.check_heldout(policy, eps, allow_train_targets=False)
    with pytest.raises(DeixisError, match=r"trained on 1 of the evaluation targets \(t0\); evaluate"):
        pr.check_heldout(policy, eps[:1] + eps[4:], allow_train_targets=False)
    assert pr.check_heldout(policy, eps, allow_train_targets=True).counts() == {pr.NEVER_SEEN: 1, pr.TRAINED_ON: 4}
    assert pr.check_heldout(policy, eps[4:], allow_train_targets=False).per_episode == [pr.NEVER_SEEN]


def test_ground_truth_rows_are_named_by_rule(episodes):
    assert pr.ground_truth_name() == "ground truth"
    assert pr.ground_truth_name("eye_fingertip") == "ground truth (eye-fingertip rule)"
    row = pr.ground_truth_result(episodes[:2], "peak", rule="eye_fingertip")
    assert row.name == "ground truth (eye-fingertip rule)"
    assert [len(c) for c in row.curves] == [ep.steps("peak", 1 / 30, "eye_fingertip") + 1 for ep in episodes[:2]]
    for curve, ep in zip(row.curves, episodes[:2]):
        assert np.argmax(curve) == len(curve) - 1  # the "peak" horizon ends at the rule's own peak
    assert row.summary["fall_rate"] == {"mean": 0.0, "sd": 0.0, "n": 2}
    one = pr.ground_truth_result(episodes[:1], "full")
    assert one.summary["fall_rate"]["sd"] == 0.0 and len(one.curves[0]) == episodes[0].steps("full", 1 / 30) + 1
    angles = one.per_episode[0]
    assert angles["angle_deg"] == angles["angle_forearm_deg"]


def test_policy_settings_read_from_the_file():
    assert pr.context_slots(Recorded(sim={"context_objects": 3})) == 3
    assert pr.context_slots(Recorded(sim={"context_objects": None})) == 0 and pr.context_slots(Recorded()) == 0
    assert pr.policy_rule(Recorded()) == "forearm"
    assert pr.policy_rule(Recorded(sim={"pointing_rule": "eye_fingertip"})) == "eye_fingertip"
    with pytest.raises(DeixisError, match=r"horizon must be one of \('peak', 'full'\), got 'apex'"):
        pr.run_policy(Recorded(), [], horizon="apex")


def test_onsets_apexes_and_the_aligned_distance():
    wrist = np.zeros((6, 3))
    wrist[3:, 0] = [0.02, 0.031, 0.05]
    assert pr.movement_onset(wrist) == 4  # first step more than 3 cm from the start
    assert pr.movement_onset(wrist, travel=0.01) == 3
    assert pr.movement_onset(np.zeros((5, 3))) == 5  # never moves
    tip = np.array([[-1.0, 0, 0], [0.0, 0, 0], [-0.5, 0.8, 0], [-1.0, 0.9, 0]])
    assert pr.apex_index(tip) == 1  # farthest from where it started (not from the origin, nor from frame 1)
    ref = np.zeros((4, 1, 3))
    ref[:, 0, 0] = [0.0, 0.0, 1.0, 2.0]  # moves from step 2
    sim = np.zeros((3, 1, 3))
    sim[:, 0, 0] = [1.0, 2.0, 2.5]  # moves at once; shorter than ref: its last step is held
    # ref from 2: [1, 2]; sim from 0: [1, 2] -> distance 0
    assert pr.aligned_style_distance(sim, ref, 0, 2) == 0.0
    # sim from 1: [2, 2.5] against [1, 2] -> mean 0.75
    assert pr.aligned_style_distance(sim, ref, 1, 2) == pytest.approx(0.75)
    # sim from 2: [2.5, 2.5 (held)] against [1, 2] -> mean 1.0
    assert pr.aligned_style_distance(sim, ref, 2, 2) == pytest.approx(1.0)
    # a reference that never moves is compared unshifted: [0, 0, 1, 2] against [1, 2, 2.5, 2.5]
    assert pr.aligned_style_distance(sim, ref, 1, 4) == pytest.approx(np.mean([1.0, 2.0, 1.5, 0.5]))


def test_the_best_moment_is_the_smallest_angle_under_the_policys_rule():
    forearm = np.radians([[30.0, 10.0, 20.0, np.nan]])
    eye = np.radians([[25.0, 15.0, 5.0, np.nan]])
    roll = pr.Rollout(None, None, None, None, None, 1 / 30, {"forearm": forearm, "eye_fingertip": eye})
    got = pr.best_moment_angles(roll, 0, 3, "forearm")
    assert got == pytest.approx({"angle_deg": 10.0, "angle_forearm_deg": 10.0, "angle_eye_fingertip_deg": 15.0})
    got = pr.best_moment_angles(roll, 0, 3, "eye_fingertip")
    assert got == pytest.approx({"angle_deg": 5.0, "angle_forearm_deg": 20.0, "angle_eye_fingertip_deg": 5.0})
    assert pr.best_moment_angles(roll, 0, 2, "eye_fingertip")["angle_deg"] == pytest.approx(15.0)  # only the live


def test_robust_stats_and_the_per_quadrant_summary():
    assert pr.robust_stats([1.0, 2.0, 3.0, 10.0]) == pytest.approx(
        {"mean": 4.0, "sd": np.std([1, 2, 3, 10], ddof=1), "median": 2.5, "p90": 7.9, "n": 4})
    assert pr.robust_stats([2.0]) == {"mean": 2.0, "sd": 0.0, "median": 2.0, "p90": 2.0, "n": 1}
    assert pr.robust_stats([1.0, 3.0])["sd"] == pytest.approx(np.sqrt(2.0))
    front = at([2.0, 1.0, 2.0], [2.0, 1.0, 1.8])
    assert not pr.spans_space(front)
    eps = front + at([-2.0, -1.0, 0.5])
    assert pr.spans_space(eps)
    rows = [{"r_max": 0.5, "fell": 0.0, "imitation_error_m": 0.1},
            {"r_max": 0.7, "fell": 1.0, "imitation_error_m": 0.3},
            {"r_max": 0.2, "fell": 0.0, "imitation_error_m": 0.2, "angle_deg": 40.0}]
    s = pr.space_summary(rows, eps)
    assert list(s["per_quadrant"]) == ["front_left_top", "back_right_bottom"]  # in QUADRANTS' order, only those seen
    fl = s["per_quadrant"]["front_left_top"]
    assert set(fl) == {"r_max", "style_distance_m", "fall_rate"}
    assert fl["r_max"]["mean"] == pytest.approx(0.6) and fl["fall_rate"]["mean"] == 0.5
    assert fl["style_distance_m"]["mean"] == pytest.approx(0.2)
    assert s["per_quadrant"]["back_right_bottom"]["angle_deg"]["n"] == 1
    assert s["overall"]["r_max"]["n"] == 3 and s["overall"]["angle_deg"]["n"] == 1


def test_a_target_is_trained_on_when_any_one_training_target_is_within_a_centimetre():
    # Several training targets: each is its own distance away (not the norm of all offsets together).
    eps = at([0.5, 0.5, 0.5], [0.9, 0.9, 0.9])
    many = Recorded({"train_targets": [[2.0, 2.0, 2.0], [0.505, 0.5, 0.5], [-1.0, 0.0, 1.0]]}, RECORD)
    assert pr.heldout_status(many, eps).per_episode == [pr.TRAINED_ON, pr.NEVER_SEEN]


def test_the_ground_truth_has_no_style_distance_and_no_falls(episodes):
    row = pr.ground_truth_result(episodes[:2], "full")
    for ep in row.per_episode:
        assert (ep["fell"], ep["imitation_error_m"], ep["imitation_error_aligned_m"]) == (0.0, 0.0, 0.0)
    for key in ("imitation_error_m", "imitation_error_aligned_m"):
        assert row.summary[key]["mean"] == 0.0 and row.summary[key]["n"] == 2
