"""Numbers a reviewer can trust: a validation split that keeps test held out, the training record that policy
files carry (and `deixis info` prints), and the held-out guard's per-target status in evaluation tables."""

import json
import shutil
from collections import Counter

import numpy as np
import pytest

from deixis.cli import main
from deixis.errors import DeixisError
from deixis.evaluation.protocol import (IN_REGION, NEVER_SEEN, TRAINED_ON, UNKNOWN, check_heldout,
                                        heldout_episodes, heldout_status)
from deixis.evaluation.training_check import TrainingCheck, validation_clips
from deixis.experiments import Experiment
from deixis.pointing import quadrant
from deixis.provenance import command_line, environment_record
from deixis.rl.policy import load_policy
from deixis.sim.config import SimConfig
from deixis.training.trainer import Trainer, reference_clips, training_record

TRAINING_SELECTIONS = ("train", "front", "dm4", "dm16", "dm32", "amp_fr")


def test_val_split_is_12_front_movements_disjoint_from_test_and_training(synthetic_dataset):
    ds = synthetic_dataset
    val, test = ds.selection("val").refs, ds.selection("test").refs
    assert len(val) == 12 and len(test) == 12
    quadrants = Counter(quadrant(ds.movement_target(r).position) for r in val)
    assert quadrants == {"front_left_top": 3, "front_right_top": 3, "front_left_bottom": 3, "front_right_bottom": 3}
    assert not set(val) & set(test)
    for name in TRAINING_SELECTIONS:
        assert not set(ds.selection(name).refs) & (set(val) | set(test)), name
    # every single-target movement is in exactly one of train, val360, test360
    single = set(ds.selection("single").refs)
    val360, test360 = set(ds.selection("val360").refs), set(ds.selection("test360").refs)
    assert set(ds.selection("train").refs) | val360 | test360 == single
    assert len(ds.selection("train")) + 48 == len(single)


def test_trainer_check_looks_at_val_and_refuses_test(synthetic_dataset):
    exp = Experiment.from_dict({"data": {"dataset": str(synthetic_dataset.root), "selection": "dm4"}})
    assert [c.meta["take"] for c in validation_clips(exp)] == [r.take for r in synthetic_dataset.selection("val").refs]
    with pytest.raises(DeixisError, match="never looks at the test split"):
        validation_clips(exp, "test")
    no_val = Experiment.from_dict({"data": {"source": "demo"}})
    assert TrainingCheck(no_val, reference_clips(no_val.data)).split is None


def tiny_dataset_experiment(root):
    return Experiment.from_dict({
        "name": "tiny-record", "data": {"dataset": str(root), "selection": "dm4"},
        "ppo": {"actor_hidden": [16], "critic_hidden": [16], "epochs": 1, "minibatch_size": 64},
        "train": {"num_envs": 2, "steps_per_iteration": 8, "total_samples": 32, "eval_every": 2,
                  "checkpoint_every": 2, "eval_episodes": 2}})


@pytest.mark.slow
def test_policy_file_carries_the_training_record_and_info_prints_it(tmp_path, synthetic_dataset, capsys):
    exp = tiny_dataset_experiment(synthetic_dataset.root)
    clips = reference_clips(exp.data)
    check = TrainingCheck(exp, clips)
    record = training_record(exp, clips, command="deixis train tiny.yaml --seed 0", eval_split=check.split)
    trainer = Trainer(exp, tmp_path / "run", clips=clips, progress=False, tensorboard=False, evaluate=check,
                      record=record)
    summary = trainer.train()

    assert summary["heldout_split"] == "val" and summary["heldout_episodes"] == 12
    assert all(e["heldout_split"] == "val" for e in summary["eval_history"])
    policy = load_policy(tmp_path / "run" / "policy.pt")
    stored = policy.meta["training"]
    assert stored["command"] == "deixis train tiny.yaml --seed 0"
    assert stored["config"]["data"]["selection"] == "dm4" and stored["seed"] == 0
    assert stored["eval_split"] == "val"
    data = stored["dataset"]
    assert data["content_hash"] == synthetic_dataset.content_hash() and data["generator_version"] >= 4
    assert data["movements"] == [f"{r.take}#{r.index}" for r in synthetic_dataset.selection("dm4").refs]
    for key in ("deixis", "git_commit", "torch", "mujoco", "numpy", "cpu", "torch_cpu_capability"):
        assert stored["environment"][key], key
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["training"]["command"] == stored["command"]

    assert main(["info", str(tmp_path / "run" / "policy.pt")]) == 0
    out = capsys.readouterr().out
    assert "command    deixis train tiny.yaml --seed 0" in out
    assert data["content_hash"] in out and "checked on 'val'" in out and "selection: dm4" in out
    assert "rule       forearm (elbow -> wrist)" in out


def test_a_resumed_run_keeps_its_first_record_and_adds_the_resume(tmp_path, synthetic_dataset):
    exp = tiny_dataset_experiment(synthetic_dataset.root)
    clips = reference_clips(exp.data)
    first = Trainer(exp, tmp_path / "run", clips=clips, progress=False, tensorboard=False,
                    record=training_record(exp, clips, command="deixis train a"))
    exp.train.total_samples = 16
    first.train()
    exp.train.total_samples = 32
    again = Trainer(exp, tmp_path / "run", clips=clips, progress=False, tensorboard=False,
                    record=training_record(exp, clips, command="deixis train a --resume"))
    again.train(resume=True)
    record = load_policy(tmp_path / "run" / "policy.pt").meta["training"]
    assert record["command"] == "deixis train a"
    assert [r["command"] for r in record["resumed"]] == ["deixis train a --resume"]


def test_content_hash_follows_the_data_not_the_folder(tmp_path, synthetic_dataset):
    copy = tmp_path / "copy"
    shutil.copytree(synthetic_dataset.root, copy)
    from deixis.dataset import Dataset

    twin = Dataset.open(copy)
    assert twin.content_hash() == synthetic_dataset.content_hash()
    twin.set_selection("val", twin.selection("val").refs[:3])  # selections are not data
    assert twin.content_hash() == synthetic_dataset.content_hash()
    entry = twin.take_entry(twin.take_names()[0])
    entry.targets[0].position[2] += 0.01
    assert twin.content_hash() != synthetic_dataset.content_hash()


class FakePolicy:
    name = "fake"

    def __init__(self, meta):
        self.meta = meta
        self.sim_config = meta.get("sim_config", {})


def goal(**changes):
    sim = SimConfig().with_updates(**changes).to_dict()
    return {"goal": {k: sim["goal"][k] for k in ("target_source", "target_region", "target_jitter")}}


def test_heldout_status_per_target(synthetic_dataset):
    episodes = heldout_episodes(synthetic_dataset, "test")[:3]
    near, far = episodes[0].target, np.array([9.0, 9.0, 9.0])

    clip_trained = FakePolicy({"train_targets": [list(far)], "sim_config": goal()})
    assert heldout_status(clip_trained, episodes).per_episode == [NEVER_SEEN] * 3
    assert heldout_status(clip_trained, episodes).label() == "3 never seen"

    seen = FakePolicy({"train_targets": [list(near)], "sim_config": goal()})
    assert heldout_status(seen, episodes).per_episode[0] == TRAINED_ON
    with pytest.raises(DeixisError, match="allow-train-targets"):
        check_heldout(seen, episodes, allow_train_targets=False)
    assert check_heldout(seen, episodes, allow_train_targets=True).counts()[TRAINED_ON] == 1

    jittered = FakePolicy({"train_targets": [list(near + 0.05)], "sim_config": goal(target_jitter=0.2)})
    assert heldout_status(jittered, episodes).per_episode[0] == IN_REGION
    narrow = FakePolicy({"train_targets": [list(near + 0.05)], "sim_config": goal(target_jitter=0.05)})
    assert heldout_status(narrow, episodes).per_episode[0] == NEVER_SEEN

    box = [[t - 0.1, t + 0.1] for t in near]
    region = FakePolicy({"train_targets": [], "sim_config": goal(target_source="region", target_region=box)})
    assert heldout_status(region, episodes).per_episode == [IN_REGION, NEVER_SEEN, NEVER_SEEN]

    unrecorded = FakePolicy({})
    status = heldout_status(unrecorded, episodes)
    assert status.per_episode == [UNKNOWN] * 3 and "no training record" in status.label()


@pytest.mark.slow
def test_evaluation_tables_say_what_each_policy_saw(tmp_path, synthetic_dataset):
    from deixis.evaluation.runner import evaluate

    class Rest(FakePolicy):
        def __init__(self, name, meta):
            super().__init__({"experiment": name, **meta, "sim_config": {**SimConfig().to_dict(),
                                                                         **meta.get("sim_config", {})}})
            self.name = name
            if not meta:
                for key in ("target_source", "target_region", "target_jitter"):
                    self.sim_config["goal"].pop(key)

        def act(self, obs, deterministic=True):
            return np.zeros((len(obs), 28))

    recorded = Rest("recorded", {"train_targets": [[9.0, 9.0, 9.0]]})
    unknown = Rest("unrecorded", {})
    result = evaluate([recorded, unknown], synthetic_dataset, tmp_path, horizon="peak")
    md = (tmp_path / "tables.md").read_text()
    assert "| recorded | ours | forearm | 12 never seen |" in md
    assert "| unrecorded | ours | forearm | 12 unknown (no training record: train_targets" in md
    payload = json.loads((tmp_path / "results.json").read_text())
    assert payload["selection"] == "test"
    assert payload["heldout"]["recorded"]["counts"] == {NEVER_SEEN: 12}
    assert payload["heldout"]["unrecorded"]["counts"] == {UNKNOWN: 12}
    assert result.heldout["recorded"].per_episode == [NEVER_SEEN] * 12


def test_environment_record_and_command_line():
    env = environment_record()
    assert env["torch"] and env["mujoco"] and env["numpy"] and env["cpu"]
    assert isinstance(env["torch"], str) and type(env["torch"]) is str
    assert command_line(["/x/bin/deixis", "train", "amp-fr", "--out", "a b"]) == "deixis train amp-fr --out 'a b'"


ROUND_ONE_POLICIES = ("amp-fr", "dm16", "dm16-wr", "dm32", "dm4")


def test_bundled_policies_say_what_they_were_checked_on():
    from deixis.rl.policy import bundled_policies, bundled_summary_file

    for name in bundled_policies():
        record = load_policy(name).meta["training"]
        summary = json.loads(bundled_summary_file(name).read_text())
        if name in ROUND_ONE_POLICIES:  # trained before val existed: their records were reconstructed
            assert record["eval_split"] == "test" and summary["heldout_split"] == "test", name
            assert "reconstructed" in record["note"], name
        else:  # trained since: the trainer wrote the record, and the check never saw a test split
            assert record["eval_split"] in ("val", "val360", "val_sphere"), name
            assert summary["heldout_split"] == record["eval_split"], name
            commit = record["environment"]["git_commit"]
            # A run started from uncommitted source must say which commit holds what it trained with.
            assert commit and (not commit.endswith("+dirty") or "committed as" in record.get("note", "")), name
    assert load_policy("anywhere").meta["training"]["eval_split"] == "val360"


def test_default_dataset_is_the_shipped_copy_everywhere(tmp_path, monkeypatch, capsys):
    from deixis.dataset import Dataset
    from deixis.default_data import default_dataset, shipped_dataset_path

    shipped = Dataset.open(shipped_dataset_path())
    recorded = shipped.info["shipped"]
    assert shipped.content_hash() == recorded["content_hash"] and len(shipped.movements()) == 122

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    first = default_dataset()
    assert "copying the shipped copy" in capsys.readouterr().out
    assert first.content_hash() == recorded["content_hash"]
    # A cache generated on this machine (not the shipped copy) is replaced by it, and says so.
    info = first.info
    info.pop("shipped")
    first.save()
    again = default_dataset()
    assert "replacing it" in capsys.readouterr().out
    assert again.info["shipped"] == recorded
    default_dataset()
    assert capsys.readouterr().out == ""  # opened as is from now on
    # A cache copied before a release added a selection (here: anywhere) gets the shipped copy's selections.
    again.selections.pop("anywhere")
    again.save()
    refreshed = default_dataset()
    assert "lacks the shipped copy's selection(s) anywhere" in capsys.readouterr().out
    assert "anywhere" in refreshed.selections


def test_data_selections_builds_val_for_a_dataset_without_it(tmp_path, capsys, synthetic_dataset):
    from deixis.dataset import Dataset

    copy = tmp_path / "ds"
    shutil.copytree(synthetic_dataset.root, copy)
    ds = Dataset.open(copy)
    for name in ("val", "test", "train"):
        ds.selections.pop(name)
    ds.save()
    assert main(["data", "selections", str(copy)]) == 0
    rebuilt = Dataset.open(copy)
    assert rebuilt.selection("val").refs == synthetic_dataset.selection("val").refs
    assert rebuilt.selection("test").refs == synthetic_dataset.selection("test").refs
    assert "selections written" in capsys.readouterr().out


def test_two_commands_started_together_copy_the_shipped_set_once(tmp_path, monkeypatch, capsys):
    import threading

    from deixis.default_data import default_dataset

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    opened = []
    threads = [threading.Thread(target=lambda: opened.append(default_dataset())) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert capsys.readouterr().out.count("copying the shipped copy") == 1
    assert len({ds.content_hash() for ds in opened}) == 1 and len(opened) == 2
    assert [p.name for p in (tmp_path / "cache" / "deixis").iterdir() if not p.name.startswith(".")] == \
        ["synthetic-v1-seed0"]  # no staging folder left


def test_360_splits_cover_every_quadrant_disjoint_from_training(synthetic_dataset):
    from deixis.pointing import QUADRANTS

    ds = synthetic_dataset
    t360, v360 = ds.selection("test360").refs, ds.selection("val360").refs
    assert len(t360) == len(v360) == 24
    for refs, front in ((t360, "test"), (v360, "val")):
        assert Counter(quadrant(ds.movement_target(r).position) for r in refs) == {q: 3 for q in QUADRANTS}
        assert {r for r in refs if quadrant(ds.movement_target(r).position).startswith("front")} == set(
            ds.selection(front).refs)
        assert {ds.movement(r).hand for r in refs} == {"left", "right"}
        assert set(refs) <= set(ds.selection("single").refs)
    assert not set(t360) & set(v360)
    for name in TRAINING_SELECTIONS:
        assert not set(ds.selection(name).refs) & (set(t360) | set(v360)), name


def test_front_selections_are_what_they_were_before_the_360_splits(synthetic_dataset):
    """The back movements come from a stream of their own: test, val, front, dm* and amp_fr did not move
    (recorded from the generator-version-4 shipped dataset)."""
    from pathlib import Path

    recorded = json.loads((Path(__file__).parent / "data_front_selections_v4.json").read_text())
    for name, movements in recorded.items():
        assert [f"{r.take}#{r.index}" for r in synthetic_dataset.selection(name).refs] == movements, name


def test_shipped_dataset_keeps_its_takes_after_the_360_splits():
    from deixis.dataset.folder import Dataset
    from deixis.default_data import shipped_dataset_path
    from deixis.synth import GENERATOR_VERSION

    ds = Dataset.open(shipped_dataset_path())
    assert ds.info["generator_version"] == GENERATOR_VERSION == 5
    assert ds.content_hash() == ds.info["shipped"]["content_hash"] == (
        "sha256:bb9ed6aa77c0b20356a595710566d67b4dee0c0b178760c3297c99cce9e86dd2")
    assert "test360" in ds.selections and "val360" in ds.selections
