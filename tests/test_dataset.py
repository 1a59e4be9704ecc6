"""The dataset folder: index round trip, movement clips, selections, segment write-back, errors."""

import json

import numpy as np
import pytest

from deixis.body import humanoid
from deixis.dataset import FORMAT_VERSION, Dataset, MovementRef
from deixis.errors import DeixisError, FormatError
from deixis.motion.clip import MotionClip, Movement, SpeechEvent, Target


def _take(n=600, fps=120.0):
    h = humanoid()
    root_pos, root_quat = h.standing_root()
    joints = np.tile(h.rest_pose(), (n, 1))
    t = np.arange(n) / fps
    joints[:, h.joint("right_shoulder_y")] -= np.clip(np.sin(np.pi * (t - 0.5) / 1.5), 0, None) * (t < 2.0)
    return MotionClip(fps, np.tile(root_pos, (n, 1)), np.tile(root_quat, (n, 1)), joints,
                      targets=[Target("a", [2.0, -1.0, 1.5], 0.2), Target("b", [2.0, 1.0, 0.5], 2.1)],
                      movements=[Movement("right", 0.5, 1.25, 1.5, 2.0, "a"), Movement("left", 2.5, 3.0, 3.5, 4.5, "b")],
                      speech=[SpeechEvent("that", 1.0, 1.2)], source="test")


@pytest.fixture
def ds(tmp_path):
    ds = Dataset.create(tmp_path / "ds", name="tiny")
    ds.add_take("take1", _take(), "single", movement_source="generator")
    ds.set_selection("train", [MovementRef("take1", 0), MovementRef("take1", 1)])
    ds.set_selection("raise", [MovementRef("take1", 1)], phase="raise")
    ds.save()
    return Dataset.open(tmp_path / "ds")


def test_round_trip_keeps_annotations(ds):
    assert ds.take_names() == ["take1"] and ds.task("take1") == "single"
    clip = ds.load_take("take1")
    assert [t.id for t in clip.targets] == ["a", "b"] and clip.targets[1].onset == pytest.approx(2.1)
    assert len(clip.movements) == 2 and clip.speech[0].word == "that"
    assert ds.movements() == [MovementRef("take1", 0), MovementRef("take1", 1)]
    assert ds.movement_target(MovementRef("take1", 1)).id == "b"


def test_movement_clip_cuts_one_movement(ds):
    clip = ds.movement_clip(MovementRef("take1", 0), pad=0.25)
    assert clip.duration == pytest.approx(2.0, abs=1 / 120)
    assert len(clip.movements) == 1 and clip.movements[0].start == pytest.approx(0.25)
    assert [t.id for t in clip.targets] == ["a"]
    raised = ds.selection_clips("raise")[0]
    m = raised.movements[0]
    assert raised.duration == pytest.approx(0.5 + 0.5, abs=1 / 120)
    assert m.rise_end == pytest.approx(0.75) and m.end <= raised.duration + 1e-9


def test_set_movements_remaps_selections(ds):
    ds.set_movements("take1", [Movement("left", 2.4, 3.0, 3.6, 4.4, "b")])
    ds.save()
    again = Dataset.open(ds.root)
    assert again.movements("train") == [MovementRef("take1", 0)]
    assert again.take_entry("take1").movement_source == "segmentation"


def test_bad_folders_give_clear_errors(tmp_path, ds):
    with pytest.raises(DeixisError, match="does not exist"):
        Dataset.open(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FormatError, match="no dataset.json"):
        Dataset.open(tmp_path / "empty")
    index = json.loads((ds.root / "dataset.json").read_text())
    index["format_version"] = FORMAT_VERSION + 1
    (ds.root / "dataset.json").write_text(json.dumps(index))
    with pytest.raises(FormatError, match="version"):
        Dataset.open(ds.root)


def test_unknown_selection_and_bad_target(ds):
    with pytest.raises(DeixisError, match="no selection"):
        ds.movements("nope")
    with pytest.raises(DeixisError, match="does not have"):
        ds.set_movements("take1", [Movement("left", 2.4, 3.0, 3.6, 4.4, "zzz")])


def test_default_dataset_is_generated_once_when_two_callers_race(tmp_path, monkeypatch):
    import threading
    import time

    import deixis.synth
    from deixis.dataset import Dataset
    from deixis.default_data import default_dataset

    monkeypatch.delenv("DEIXIS_DATA", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    # a package without the shipped copy generates the set
    monkeypatch.setattr("deixis.default_data.shipped_dataset_path", lambda distribution="paper": tmp_path / "no-shipped-copy")
    calls = []

    def slow_generate(out, seed=0, progress=True, force=False, distribution="paper"):
        calls.append(out)
        time.sleep(0.3)  # the other caller arrives while this one is still writing
        ds = Dataset.create(out, synthetic=True, generator_version=deixis.synth.GENERATOR_VERSION)
        ds.save()
        return Dataset.open(out)

    monkeypatch.setattr(deixis.synth, "generate_dataset", slow_generate)
    opened = []
    threads = [threading.Thread(target=lambda: opened.append(default_dataset(progress=False))) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and len(opened) == 2
