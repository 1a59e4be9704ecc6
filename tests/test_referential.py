"""``deixis evaluate --referential``: referential.json's layout, Table V, the figure; the targets and scenes."""

import json

import numpy as np

import pytest

from deixis.body import N_JOINTS, Pose, humanoid
from deixis.cli import main
from deixis.errors import DeixisError
from deixis.evaluation.protocol import heldout_episodes
from deixis.context import make_scene
from deixis.evaluation.referential import (CUE_ANGLES, EYE_WEIGHTS, MATRIX_OBSERVERS, MATRIX_VIEWPOINTS, RefTarget,
                                           bootstrap_ci, build_scenes, cue_agreement,
                                           gesture_features, observer_matrix, policy_hold_poses, referential_targets,
                                           scene_seed, wilson, worst_case)
from deixis.sim.observations import observation_layout

SEPARATIONS = {"5", "10", "20", "40"}


@pytest.mark.slow
def test_evaluate_referential_writes_the_documented_layout(synthetic_dataset, tmp_path, capsys):
    out = tmp_path / "eval"
    assert main(["evaluate", "dm4", "--dataset", str(synthetic_dataset.root), "--out", str(out), "--referential",
                 "--referential-targets", "14"]) == 0
    printed = capsys.readouterr().out
    assert "Table V" in printed and "referential [1/1] dm4" in printed
    data = json.loads((out / "referential.json").read_text())
    assert set(data["results"]) == {"ground truth", "dm4"}
    for row, n in (("ground truth", 12), ("dm4", 14)):
        assert set(data["results"][row]) == {"arm", "eye", "bayes", "worst"}
        for observer in ("arm", "eye", "bayes"):
            by_sep = data["results"][row][observer]
            assert set(by_sep) == SEPARATIONS
            for entry in by_sep.values():
                assert set(entry) == {"accuracy", "legibility", "ci95", "n"} and entry["n"] == n
                assert 0 <= entry["accuracy"] <= 1 and 0 <= entry["legibility"] <= 1
                lo, hi = entry["ci95"]["accuracy"]
                assert lo <= entry["accuracy"] <= hi
                if observer != "bayes":  # deterministic readers: legibility is accuracy
                    assert entry["legibility"] == entry["accuracy"]
    assert data["results_recorded"]["dm4"]["arm"]["40"]["n"] == 12
    assert data["targets"] == {**data["targets"], "total": 14, "recorded": 12, "region": 2}
    assert data["viewpoint"]["name"] == "facing"
    assert set(data["gesture"]) == {"ground truth", "dm4"} and set(data["gesture"]["dm4"]) == {"all", "recorded"}
    assert data["gesture"]["dm4"]["all"]["any"]["n"] == 14  # blind to the scene: one gesture for every separation
    assert data["gesture"]["ground truth"]["recorded"]["any"]["n"] == 12
    assert "How the gestures are made" in (out / "referential.md").read_text()
    assert "Table V" in (out / "referential.md").read_text()
    assert "referential.md" in (out / "tables.md").read_text()
    assert (out / "referential.png").stat().st_size > 10_000
    # The eye-weight sensitivity scores the same poses again: at the viewpoint's own weight it is the bayes row.
    sens = data["eye_weight_sensitivity"]
    assert sens["weights"] == list(EYE_WEIGHTS) and sens["default"] == 0.5 and "placeholder" in sens["note"]
    for row in ("ground truth", "dm4"):
        assert sens["results"][row]["0.5"] == data["results"][row]["bayes"]
        assert set(sens["results"][row]) == {f"{w:g}" for w in EYE_WEIGHTS}
    assert sens["results_recorded"]["dm4"]["0.5"] == data["results_recorded"]["dm4"]["bayes"]
    assert "How much the bayes reading's eye weight matters" in (out / "referential.md").read_text()
    assert (out / "referential_eye_weight.png").stat().st_size > 10_000
    # The headline: the worst case over every observer from every viewpoint, the full matrix beside it.
    matrix = data["observer_matrix"]
    assert matrix["observers"] == list(MATRIX_OBSERVERS) and matrix["viewpoints"] == ["facing", "beside", "behind"]
    for results, cells in ((data["results"], matrix["results"]),
                           (data["results_recorded"], matrix["results_recorded"])):
        assert set(cells) == {"ground truth", "dm4"}
        for row, by_observer in cells.items():
            assert set(by_observer) == set(MATRIX_OBSERVERS)
            assert all(set(by_view) == set(MATRIX_VIEWPOINTS) for by_view in by_observer.values())
            # The facing bayes reading at its own weight is Table V's bayes row.
            assert by_observer["bayes w=0.5"]["facing"] == results[row]["bayes"]
            assert by_observer["arm"]["behind"] == results[row]["arm"]
            for sep, worst in results[row]["worst"].items():
                assert set(worst) == {"accuracy", "observer", "viewpoint", "ci95", "n", "tied"}
                accuracies = [v[sep]["accuracy"] for by_view in by_observer.values() for v in by_view.values()]
                assert worst["accuracy"] == min(accuracies)
                cell = by_observer[worst["observer"]][worst["viewpoint"]][sep]
                assert worst["ci95"] == cell["ci95"]["accuracy"] and worst["n"] == cell["n"]
                assert [worst["observer"], worst["viewpoint"]] in worst["tied"]
    cues = data["cue_agreement"]
    assert set(cues) == {"ground truth", "dm4"} and set(cues["dm4"]) == {"all", "recorded"}
    for stats in (cues["ground truth"]["recorded"]["any"], cues["dm4"]["all"]["any"]):
        assert set(stats) == set(CUE_ANGLES)
        assert all(set(s) == {"mean", "median", "p90", "n"} and s["median"] <= s["p90"] for s in stats.values())
    assert cues["dm4"]["all"]["any"]["arm_eye_deg"]["n"] == 14
    # The ground truth's arm-eye angle is the gesture table's (the same angle, read the same way).
    assert cues["ground truth"]["recorded"]["any"]["arm_eye_deg"]["median"] == pytest.approx(
        data["gesture"]["ground truth"]["recorded"]["any"]["arm_eye_angle_deg"], abs=0.01)
    table = (out / "referential.md").read_text()
    assert table.index("worst case") < table.index("Table V per observer") and "Cue agreement" in table
    assert (out / "referential_matrix.png").stat().st_size > 10_000


def test_referential_flags_need_referential(synthetic_dataset, tmp_path, capsys):
    for flag in (["--referential-targets", "5"], ["--referential-seed", "1"]):
        assert main(["evaluate", "dm4", "--dataset", str(synthetic_dataset.root), "--out", str(tmp_path / "e"),
                     *flag]) == 2
        assert "add --referential" in capsys.readouterr().err
    assert main(["evaluate", "dm4", "--dataset", str(synthetic_dataset.root), "--out", str(tmp_path / "e"),
                 "--referential", "--referential-seed", "-1"]) == 2
    assert "--referential-seed must be 0 or more" in capsys.readouterr().err
    assert not (tmp_path / "e").exists()


def test_another_referential_seed_gives_other_targets_and_scenes(synthetic_dataset):
    episodes = heldout_episodes(synthetic_dataset)
    base, other = referential_targets(episodes, 20, seed=0), referential_targets(episodes, 20, seed=1)
    np.testing.assert_array_equal(base[0].target, other[0].target)  # the recorded targets stay
    assert not np.allclose(base[-1].target, other[-1].target)
    assert scene_seed(0) == 0
    a, b = build_scenes(base[:2], seed=scene_seed(0)), build_scenes(base[:2], seed=scene_seed(1))
    assert not np.allclose(a[10.0][0].objects, b[10.0][0].objects)


def test_targets_and_scenes_are_the_held_out_ones_then_region_targets(synthetic_dataset):
    episodes = heldout_episodes(synthetic_dataset)
    targets = referential_targets(episodes, 30, seed=0)
    assert len(targets) == 30 and sum(t.recorded for t in targets) == 12
    np.testing.assert_allclose(targets[0].target, episodes[0].target)
    region = [t for t in targets if not t.recorded]
    assert all(t.hand == ("left" if t.target[1] > 0.05 else "right") for t in region)
    again = referential_targets(episodes, 30, seed=0)
    np.testing.assert_array_equal(np.stack([t.target for t in targets]), np.stack([t.target for t in again]))
    assert len(referential_targets(episodes, 5)) == 5
    scenes = build_scenes(targets[:3])
    assert set(scenes) == {5.0, 10.0, 20.0, 40.0}
    for sep, per_target in scenes.items():
        for scene in per_target:
            np.testing.assert_allclose(scene.separations_deg(), sep, atol=1e-6)


def test_intervals():
    lo, hi = wilson(8, 10)
    assert 0.49 < lo < 0.5 and 0.94 < hi < 0.95  # Wilson's 95% interval for 8/10: [0.490, 0.943]
    assert wilson(0, 12)[0] == 0.0 and wilson(12, 12)[1] == 1.0
    lo, hi = bootstrap_ci(np.r_[np.zeros(50), np.ones(50)])
    assert lo < 0.5 < hi and hi - lo < 0.25


class SceneWatcher:
    """Stands still (action 0) and keeps every observation it is given: a policy with 4 context slots."""

    name = "watcher"
    meta: dict = {}

    def __init__(self, slots=4):
        self.sim_config = {"mode": "task", "context_objects": slots}
        self.seen = []

    def act(self, obs, deterministic=True):
        self.seen.append(obs.copy())
        return np.zeros((len(obs), N_JOINTS))


def test_a_context_aware_policy_is_rolled_out_in_view_of_each_separations_distractors():
    points = np.random.default_rng(3).uniform([1.0, -1.0, 0.8], [2.5, 1.0, 1.8], size=(6, 3))
    targets = [RefTarget(f"t{i}", p, "left" if p[1] > 0 else "right", 0.3, 9, False) for i, p in enumerate(points)]
    scenes = build_scenes(targets)
    watcher = SceneWatcher()
    poses, info = policy_hold_poses(watcher, targets, scenes)
    assert set(poses) == set(scenes) and info["rollouts"] == 4
    assert all(isinstance(p, Pose) and p.body_pos.shape[0] == 6 for p in poses.values())
    steps = max(t.steps for t in targets)
    assert len(watcher.seen) == 4 * steps
    context = observation_layout(False, 4)["context"]
    root = humanoid().standing_root()[0]
    for first_obs, scene_list in zip(watcher.seen[::steps], scenes.values()):
        slots = first_obs[:, context].reshape(6, 4, 4)
        assert np.all(slots[..., 3] == 1.0)  # every slot holds a distractor
        # At rest the root stands at the origin facing +x: the heading frame is the world's, shifted by the root.
        world = slots[..., :3] + root
        np.testing.assert_allclose(world, np.stack([s.distractors for s in scene_list]), atol=0.03)
    blind, _ = policy_hold_poses(SceneWatcher(slots=0), targets, scenes)
    assert isinstance(blind, Pose)  # a policy blind to the scene: one rollout, one pose for every scene
    with pytest.raises(DeixisError, match="at most 2"):
        policy_hold_poses(SceneWatcher(slots=2), targets, scenes)


def test_gesture_features_of_a_hand_made_stroke():
    # The fingertip rises along +x to 0.6 m from a fixed shoulder in 5 cm steps, stays, and comes back in 10 cm
    # steps: 16 samples at 0.6 m (the last rising one, 14 held, the first returning one), all others >= 5 cm off.
    dt = 1 / 30
    reach = np.concatenate([np.linspace(0.1, 0.6, 11), np.full(14, 0.6), np.linspace(0.6, 0.1, 6)])
    tip = np.stack([reach, np.zeros_like(reach), np.full_like(reach, 1.4)], axis=1)
    shoulder = np.tile([0.0, 0.0, 1.4], (len(reach), 1))
    eye = np.tile([0.0, 0.0, 1.4 + 0.6 * np.tan(np.radians(20))], (len(reach), 1))  # 20 deg above the arm line
    g = gesture_features(shoulder, eye, tip, dt)
    assert g["arm_extension_m"] == pytest.approx(0.6)
    assert g["arm_eye_angle_deg"] == pytest.approx(20.0)
    assert g["apex_time_s"] == pytest.approx(10 * dt)  # the first step at full reach
    assert g["hold_s"] == pytest.approx(16 * dt)


def test_point_among_distractors_reports_what_a_facing_observer_reads():
    from deixis.context import angles_at, rest_eye
    from deixis.evaluation.single import parse_distractors, point

    target = np.array([2.0, -0.5, 1.4])
    watcher = SceneWatcher()
    default = parse_distractors(None, watcher, target, "right")  # 4 placed 10 degrees from the target
    assert default.shape == (4, 3)
    np.testing.assert_allclose(np.degrees(angles_at(rest_eye(), target, default)), 10.0, atol=1e-6)
    result, _ = point(watcher, target, "right", 0.3, default)
    assert result.distractors == default.tolist() and 0.0 <= result.legibility <= 1.0
    # The scene reached the policy's observation.
    slots = watcher.seen[0][0, observation_layout(False, 4)["context"]].reshape(4, 4)
    np.testing.assert_allclose(slots[:, :3] + humanoid().standing_root()[0], default, atol=0.03)
    assert parse_distractors(None, SceneWatcher(slots=0), target, "right") is None
    with pytest.raises(DeixisError, match="does not observe distractors"):
        parse_distractors([[2.0, 0.0, 1.4]], SceneWatcher(slots=0), target, "right")
    with pytest.raises(DeixisError, match="at most 2 distractors"):
        parse_distractors([[2.0, 0.0, 1.4]] * 3, SceneWatcher(slots=2), target, "right")
    with pytest.raises(DeixisError, match="finite"):
        parse_distractors([[2.0, float("nan"), 1.4]], watcher, target, "right")


def test_the_eye_weight_decides_between_an_arm_on_a_distractor_and_an_eye_line_on_the_target():
    # A hand-made pose per target: the eye -> fingertip line runs exactly through the target, the shoulder ->
    # fingertip line through a distractor 20 degrees away. The pure arm reading (w = 0) picks the distractor,
    # the pure eye reading (w = 1) the target.
    h = humanoid()
    eye = np.array([0.09, 0.0, 1.5])
    targets = np.array([[2.0, -0.6, 1.2], [2.5, -0.2, 1.6], [1.5, -1.0, 0.9]])
    scenes = {20.0: [make_scene(t, 20.0, k=4, seed=i, eye=eye) for i, t in enumerate(targets)]}
    body = np.zeros((3, len(h.body_names), 3))
    sites = np.zeros((3, len(h.site_names), 3))
    for i, scene in enumerate(scenes[20.0]):
        tip = eye + 0.6 * (scene.target - eye) / np.linalg.norm(scene.target - eye)
        toward = scene.distractors[0] - tip
        body[i, h.body("right_shoulder")] = tip - 0.6 * toward / np.linalg.norm(toward)
        sites[i, h.site("eye")], sites[i, h.site("right_fingertip")] = eye, tip
    rotations = [np.broadcast_to(np.eye(3), a.shape + (3,)) for a in (body, sites)]
    pose = Pose(body, rotations[0], sites, rotations[1])
    by_weight = {w.removeprefix("bayes w="): by_view["facing"]
                 for w, by_view in observer_matrix(pose, ["right"] * 3, scenes).items() if w.startswith("bayes")}
    assert by_weight["0"]["20"]["accuracy"] == 0.0 and by_weight["1"]["20"]["accuracy"] == 1.0
    assert by_weight["0"]["20"]["legibility"] < 0.01 and by_weight["1"]["20"]["legibility"] > 0.99


def hand_made_poses(eye: np.ndarray, tips: np.ndarray, shoulders: np.ndarray) -> Pose:
    """Poses (N) that hold only what the observers read: the right shoulder, the eye and the right fingertip."""
    h = humanoid()
    body = np.zeros((len(tips), len(h.body_names), 3))
    sites = np.zeros((len(tips), len(h.site_names), 3))
    body[:, h.body("right_shoulder")] = shoulders
    sites[:, h.site("eye")], sites[:, h.site("right_fingertip")] = eye, tips
    rotations = [np.broadcast_to(np.eye(3), a.shape + (3,)) for a in (body, sites)]
    return Pose(body, rotations[0], sites, rotations[1])


def test_the_worst_case_picks_the_observer_a_split_pose_fools_and_cue_agreement_measures_the_split():
    # Per target two hand-made poses. Agreeing: shoulder, eye and fingertip on the eye -> target line (the arm
    # extended along the line of sight), legible to every observer. Split: the eye -> fingertip line through the
    # target, the shoulder -> fingertip line through a distractor 20 degrees away (seen from the eye).
    eye = np.array([0.09, 0.0, 1.5])
    targets = np.array([[2.0, -0.6, 1.2], [2.5, -0.2, 1.6], [1.5, -1.0, 0.9]])
    scenes = {20.0: [make_scene(t, 20.0, k=4, seed=i, eye=eye) for i, t in enumerate(targets)]}
    sight = (targets - eye) / np.linalg.norm(targets - eye, axis=1, keepdims=True)
    tips = eye + 0.6 * sight
    toward = np.stack([s.distractors[0] for s in scenes[20.0]]) - tips
    toward /= np.linalg.norm(toward, axis=1, keepdims=True)
    hands = ["right"] * 3
    agreeing = hand_made_poses(eye, tips, tips - 0.55 * sight)
    split = hand_made_poses(eye, tips, tips - 0.55 * toward)

    legible = observer_matrix(agreeing, hands, scenes)
    assert worst_case(legible)["20"]["accuracy"] == 1.0  # every observer from every viewpoint reads it right
    assert len(worst_case(legible)["20"]["tied"]) == len(MATRIX_OBSERVERS) * len(MATRIX_VIEWPOINTS)

    fooled = observer_matrix(split, hands, scenes)
    assert fooled["eye"]["behind"]["20"]["accuracy"] == 1.0 and fooled["bayes w=1"]["behind"]["20"]["accuracy"] == 1.0
    worst = worst_case(fooled)["20"]
    # The arm reader is fooled from every viewpoint (its reading does not depend on it), and so is the bayes
    # reading that weighs only the arm; of those, the arm reader is the surest of the wrong object.
    assert worst["accuracy"] == 0.0 and (worst["observer"], worst["viewpoint"]) == ("arm", "facing")
    assert {"arm", "bayes w=0"} <= {o for o, _ in worst["tied"]} and "eye" not in {o for o, _ in worst["tied"]}
    assert worst["ci95"] == wilson(0, 3) and worst["n"] == 3

    agree = cue_agreement(agreeing, hands, targets)["any"]
    for key in CUE_ANGLES:
        assert agree[key]["p90"] < 1e-3  # the cues agree, on the target
    apart = cue_agreement(split, hands, targets)["any"]
    split_deg = np.degrees(np.arccos(np.clip(np.sum(toward * sight, axis=1), -1, 1)))  # at the fingertip
    assert split_deg.min() > 20.0  # nearer the objects than the eye, so wider than the separation
    assert apart["arm_eye_deg"]["median"] == pytest.approx(np.median(split_deg), abs=0.01)
    assert apart["arm_target_deg"]["median"] == pytest.approx(np.median(split_deg), abs=0.01)
    assert apart["eye_target_deg"]["p90"] < 1e-3
