"""The sighting distribution: the paper's movements with apexes whose arm line and eye-fingertip line agree
(the head leans onto the extended arm), within the trunk and neck ranges it allows; the other distributions
are untouched (their shipped hashes are tested where they are)."""

import json

import numpy as np
import pytest

from deixis.body import humanoid
from deixis.evaluation.referential import cue_angles_deg, referential_targets
from deixis.synth.pose import SIGHTING_RANGE_DEG, ApexSolver
from test_synth_sphere import assert_paper_splits


@pytest.fixture(scope="module")
def sighting():
    from deixis.dataset import Dataset
    from deixis.default_data import shipped_dataset_path

    return Dataset.open(shipped_dataset_path("sighting"))


def _cues(solver, refs, elbow):
    h, rng = humanoid(), np.random.default_rng(0)
    apexes = [solver.solve(np.asarray(r.target), r.hand, elbow, 0.0, rng) for r in refs]
    pose = h.fk(*h.standing_root(), np.stack([a.joints for a in apexes]))
    return apexes, cue_angles_deg(pose, [r.hand for r in refs], np.stack([r.target for r in refs]))


def test_a_sighting_apex_brings_the_arm_line_onto_the_eye_line_and_keeps_the_eye_on_the_target():
    refs = referential_targets([], 12, 0)  # the referential evaluation's own region targets
    plain_apexes, plain = _cues(ApexSolver(), refs, np.radians(45))
    apexes, sight = _cues(ApexSolver(sighting=True), refs, np.radians(10))
    assert np.median(plain["arm_eye_deg"]) > 15.0  # people's way: the arm line 15-25 degrees off the eye line
    assert np.median(sight["arm_eye_deg"]) < 5.5 and np.percentile(sight["arm_eye_deg"], 90) < 7.0
    assert np.median(sight["arm_target_deg"]) < 5.5
    assert np.median(sight["eye_target_deg"]) < 1.0  # the eye-fingertip rule still holds
    h = humanoid()
    joints = np.stack([a.joints for a in apexes])
    for name, deg in SIGHTING_RANGE_DEG.items():
        assert np.all(np.abs(joints[:, h.joint(name)]) <= np.radians(deg) + 1e-6), name


def test_the_shipped_sighting_dataset_is_what_its_index_says(sighting):
    from deixis.synth.version import DISTRIBUTION_VERSIONS

    assert sighting.info["generator_version"] == DISTRIBUTION_VERSIONS["sighting"] == 7
    assert sighting.info["distribution"] == "sighting" and sighting.synthetic
    assert sighting.content_hash() == sighting.info["shipped"]["content_hash"]
    assert "--distribution sighting" in sighting.info["shipped"]["command"]
    assert "SYNTHETIC" in sighting.info["description"]


def test_its_apexes_agree_their_cues_where_the_paper_ones_do_not(sighting, synthetic_dataset):
    h = humanoid()
    medians = {}
    for name, ds in (("sighting", sighting), ("paper", synthetic_dataset)):
        truth = json.loads((ds.root / "ground_truth.json").read_text())["movements"]
        pose = h.fk(*h.standing_root(), np.array([m["apex_joints"] for m in truth]))
        cues = cue_angles_deg(pose, [m["hand"] for m in truth], np.array([m["target"] for m in truth]))
        medians[name] = {k: float(np.median(v)) for k, v in cues.items()}
        medians[name]["elbow"] = float(np.degrees(np.median([m["elbow"] for m in truth])))
    assert medians["sighting"]["arm_eye_deg"] < 5.5 < 15.0 < medians["paper"]["arm_eye_deg"]
    # the arm extended along the line of sight (the solve starts from SIGHTING_ELBOW_BEND, 5-15 degrees)
    assert medians["sighting"]["elbow"] < 20.0 < 30.0 < medians["paper"]["elbow"]
    assert medians["sighting"]["eye_target_deg"] < 3.0 and medians["paper"]["eye_target_deg"] < 3.0
    assert set(sighting.selections) == set(synthetic_dataset.selections)


def test_its_splits_hold_the_paper_splits_movements_and_targets(sighting, synthetic_dataset):
    # what is held out of the paper dataset is held out of the sighting dataset: the same takes, indices, target
    # ids and positions (its own apexes and plans draw from a stream of their own)
    assert_paper_splits(sighting, synthetic_dataset)


def test_the_builtin_name_opens_the_shipped_copy(tmp_path, monkeypatch):
    from deixis.default_data import open_dataset

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    ds = open_dataset("synthetic:sighting", progress=False)
    assert ds.info["distribution"] == "sighting" and ds.root.parent == tmp_path / "deixis"
