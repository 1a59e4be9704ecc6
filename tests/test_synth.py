"""The synthetic dataset: exact counts, Table II statistics, eye-fingertip apex, determinism, import/export."""

import hashlib
import json

import numpy as np
import pytest

from deixis.body import humanoid, wrist_positions
from deixis.dataset import Dataset, MovementRef
from deixis.errors import DeixisError, FormatError
from deixis.pointing import eye_ray_angle, pose_pointing_angle, quadrant
from deixis.synth.kinematics import hand_stats
from deixis.synth.table2 import TABLE_II
from deixis.synth.targets import QUADRANT_COUNTS


@pytest.fixture(scope="module")
def ds(synthetic_dataset):
    return synthetic_dataset


def _single(ds):
    return ds.movements("single")


def test_counts_are_exact(ds):
    refs = _single(ds)
    assert len(refs) == 83
    hands = [ds.movement(r).hand for r in refs]
    assert hands.count("right") == 51 and hands.count("left") == 32
    quads = [quadrant(ds.movement_target(r).position) for r in refs]
    assert {q: quads.count(q) for q in QUADRANT_COUNTS} == QUADRANT_COUNTS
    # Plausible hand choice: every right-side target by the right hand; crossovers only front-left.
    for r, q, hand in zip(refs, quads, hands):
        if "_right_" in q:
            assert hand == "right"
        if hand == "right" and "_left_" in q:
            assert q.startswith("front")


def test_selections(ds):
    test = ds.movements("test")
    assert len(test) == 12 and all(ds.movement_target(r).position[0] > 0 for r in test)
    assert not set(test) & set(ds.movements("train"))
    dm4, dm16, dm32 = (set(ds.movements(n)) for n in ("dm4", "dm16", "dm32"))
    # 52 front movements: 12 test and 12 val leave 28, so dm32 holds all 28 and says so
    assert len(dm4) == 4 and len(dm16) == 16 and dm4 < dm16 < dm32 == set(ds.movements("front"))
    assert len(dm32) == 28 and "of 32: the dataset has no more" in ds.selections["dm32"].description
    assert ds.selections["amp_fr"].phase == "raise"
    clip = ds.selection_clips("dm4")[0]
    m = clip.movements[0]
    pose = humanoid().fk(clip.root_pos[0], clip.root_quat[0], clip.joints[0])
    assert np.allclose(clip.joints[0], humanoid().rest_pose()) and m.start == pytest.approx(0.25, abs=1e-6)
    assert len(clip.targets) == 1 and pose.body_pos.shape == (15, 3)


@pytest.mark.slow
def test_statistics_measured_on_wrist_trajectories(ds):
    stats = {"right": [], "left": []}
    takes = {}
    for r in _single(ds):
        m = ds.movement(r)
        take = takes.setdefault(r.take, ds.load_take(r.take))
        st = hand_stats(wrist_positions(take.joints, m.hand), take.fps, m.start, m.rise_end, m.end)
        stats[m.hand].append([st.duration, st.rise_time, st.peak_speed, st.mean_speed])
    # Within 10% of Table II's means and sds, except the left hand's rise time and mean speed (+11-12%):
    # the humanoid's hand path is longer than Table II's left-hand rise time x mean speed allows (README).
    for hand, rows in stats.items():
        a = np.array(rows)
        for k, name in enumerate(("duration", "rise_time", "peak_speed", "mean_speed")):
            mean, sd = TABLE_II[hand][name]
            tm = 0.15 if (hand, name) in {("left", "rise_time"), ("left", "mean_speed")} else 0.10
            assert a[:, k].mean() == pytest.approx(mean, rel=tm), (hand, name)
            assert a[:, k].std(ddof=1) == pytest.approx(sd, rel=0.10), (hand, name)


def test_apex_follows_eye_fingertip_rule_not_forearm(ds):
    h = humanoid()
    eye, forearm = [], []
    for r in _single(ds):
        m = ds.movement(r)
        take = ds.load_take(r.take)
        i = int(round(m.rise_end * take.fps))
        pose = h.fk(take.root_pos[i], take.root_quat[i], take.joints[i])
        target = ds.movement_target(r).position
        eye.append(np.degrees(eye_ray_angle(pose, m.hand, target)))
        forearm.append(np.degrees(pose_pointing_angle(pose, m.hand, target)))
    assert max(eye) < 3.0
    assert np.median(forearm) > 10.0 and min(forearm) > 3.0


def test_speech_is_timed_to_strokes(ds):
    take = ds.load_take(ds.take_names("point_and_place")[0])
    words = [s.word for s in take.speech]
    assert words[:4] == ["put", "this", "one", "there"]
    this, there = take.speech[1], take.speech[3]
    first, second = take.movements[0], take.movements[1]
    assert abs(this.start - first.rise_end) < 0.3 and abs(there.start - second.rise_end) < 0.3


def _digest(root):
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(p.relative_to(root).as_posix().encode())
            h.update(p.read_bytes())
    return h.hexdigest()


@pytest.mark.slow
def test_the_generator_makes_the_shipped_copy(ds, generated_dataset):
    """Bit for bit on the machine type that made the shipped copy; elsewhere (the generator's last bits differ
    between CPU types) the same takes, movements, targets, hands and selections."""
    import torch

    from deixis.provenance import cpu_model

    shipped, made = ds.info["shipped"], generated_dataset
    if shipped["made_on"] == f"{cpu_model()}, torch kernels {torch.backends.cpu.get_cpu_capability()}":
        assert made.content_hash() == shipped["content_hash"]
    assert made.movements() == ds.movements() and sorted(made.selections) == sorted(ds.selections)
    assert all(made.selection(name).refs == ds.selection(name).refs for name in ds.selections)
    for ref in ds.movements():
        assert made.movement(ref).hand == ds.movement(ref).hand
        np.testing.assert_array_equal(made.movement_target(ref).position, ds.movement_target(ref).position)
    assert json.loads((ds.root / "ground_truth.json").read_text())["movements"][0]["hand"] in ("right", "left")


def test_import_bvh_folder_and_errors(ds, tmp_path):
    from deixis.dataset.importer import import_folder
    from deixis.motion.bvh import write_bvh

    src = tmp_path / "rec"
    src.mkdir()
    clip = ds.movement_clip(MovementRef("single_01", 0))
    write_bvh(clip, src / "take_a.bvh")
    (src / "targets.csv").write_text("take,target_id,x,y,z,onset\ntake_a,t1,2.0,-1.0,1.5,0.1\n")
    (src / "words.csv").write_text("take,word,start,end\ntake_a,that,0.5,0.7\n")
    out = import_folder(src, tmp_path / "imported", progress=False)
    got = out.load_take("take_a")
    assert got.targets[0].id == "t1" and got.speech[0].word == "that" and got.n_frames == clip.n_frames
    assert not out.synthetic

    (src / "targets.csv").write_text("take,target_id,x,y,z,colour\ntake_a,t1,2,-1,1.5,red\n")
    with pytest.raises(FormatError, match="unknown column"):
        import_folder(src, tmp_path / "bad1", progress=False)
    (src / "targets.csv").write_text("take,target_id,x,y,z\ntake_a,t1,2000,-1000,1500\n")
    with pytest.raises(FormatError, match="millimetres"):
        import_folder(src, tmp_path / "bad2", progress=False)
    (src / "targets.csv").write_text("take,target_id,x,y,z\ntake_a,t1,2,-1,1.5\ntake_a,t1,2,1,1.5\n")
    with pytest.raises(FormatError, match="duplicate"):
        import_folder(src, tmp_path / "bad3", progress=False)
    (src / "targets.csv").write_text("take,target_id,x,y,z\ntake_zz,t1,2,-1,1.5\n")
    with pytest.raises(FormatError, match="no recording"):
        import_folder(src, tmp_path / "bad4", progress=False)
    assert not (tmp_path / "bad4").exists()
    (src / "targets.csv").write_text("take,target_id,x,y,z\ntake_a,t1,2,-1,1.5\n")
    with pytest.raises(DeixisError, match="not empty"):
        import_folder(src, tmp_path / "imported", progress=False)


def test_import_c3d_marker_take(tmp_path):
    from deixis.dataset.importer import import_folder
    from deixis.motion.c3d import MarkerTake, write_c3d

    src = tmp_path / "rec"
    src.mkdir()
    t = np.arange(240) / 120.0
    hand = np.stack([0.1 * t, -0.2 + 0 * t, 0.8 + 0.3 * t], axis=1)
    write_c3d(MarkerTake(120.0, ["RHAND", "LHAND"], np.stack([hand, hand * [1, -1, 1]], axis=1)), src / "m1.c3d")
    (src / "targets.csv").write_text("take,target_id,x,y,z\nm1,a,2,-1,1.5\n")
    out = import_folder(src, tmp_path / "ds", progress=False)
    assert out.take_entry("m1").kind == "markers" and out.take_entry("m1").targets[0].id == "a"
    markers = out.load_markers("m1")
    assert markers.labels == ["RHAND", "LHAND"] and np.allclose(markers.positions[:, 0], hand, atol=1e-4)
    with pytest.raises(DeixisError, match="markers"):
        out.load_take("m1")


def test_default_dataset_location(monkeypatch, tmp_path, ds):
    from deixis.default_data import default_dataset, default_dataset_path

    monkeypatch.delenv("DEIXIS_DATA", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert default_dataset_path() == tmp_path / "cache" / "deixis" / "synthetic-v1-seed0"
    monkeypatch.setenv("DEIXIS_DATA", str(ds.root))
    assert default_dataset_path() == ds.root and default_dataset(progress=False).root == ds.root
    monkeypatch.setenv("DEIXIS_DATA", str(tmp_path / "missing"))
    with pytest.raises(DeixisError, match="does not exist"):
        default_dataset(progress=False)


def test_cli_errors_are_one_line(ds, capsys):
    from deixis.cli import main

    assert main(["data", "info", str(ds.root)]) == 0
    assert "SYNTHETIC" in capsys.readouterr().out
    assert main(["data", "synth", "--out", str(ds.root)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("deixis: error:") and "--force" in err[0]


@pytest.mark.slow
def test_overview_figure(ds, tmp_path):
    from deixis.dataset.figure import plot_overview

    out = plot_overview(ds, tmp_path / "overview.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


@pytest.mark.slow
def test_cached_default_dataset_is_reused_or_regenerated(monkeypatch, tmp_path, generated_dataset):
    import shutil

    from deixis.default_data import default_dataset, default_dataset_path

    ds = generated_dataset  # regenerated below: the same seed gives the same bytes
    monkeypatch.delenv("DEIXIS_DATA", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    # a package without the shipped copy generates the set (the shipped path: tests/test_provenance.py)
    monkeypatch.setattr("deixis.default_data.shipped_dataset_path", lambda distribution="paper": tmp_path / "no-shipped-copy")
    cached = default_dataset_path()
    shutil.copytree(ds.root, cached)
    assert _digest(default_dataset(progress=False).root) == _digest(ds.root)  # current: opened as is
    index = json.loads((cached / "dataset.json").read_text())
    index["generator_version"] = 1
    (cached / "dataset.json").write_text(json.dumps(index))
    again = default_dataset(progress=False)  # stale: regenerated in place
    assert again.info["generator_version"] == ds.info["generator_version"] and _digest(again.root) == _digest(ds.root)
