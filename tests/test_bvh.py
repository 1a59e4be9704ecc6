"""BVH export on the deixis skeleton, its exact round trip, and bad-file errors."""

from __future__ import annotations

import numpy as np
import pytest

from deixis import transforms as tf
from deixis.body import N_JOINTS, humanoid
from deixis.errors import DeixisError, FormatError
from deixis.motion.bvh import BVH_FROM_OURS, read_bvh, write_bvh
from deixis.motion.clip import MotionClip


def random_clip(n: int = 40, seed: int = 0) -> MotionClip:
    """Joint angles anywhere inside the ranges (shoulder pitch beyond 90 degrees included)."""
    h = humanoid()
    rng = np.random.default_rng(seed)
    lo, hi = h.joint_ranges.T
    joints = lo + (hi - lo) * rng.uniform(0.02, 0.98, (n, N_JOINTS))
    return MotionClip(120.0, rng.normal(size=(n, 3)), tf.normalize(rng.normal(size=(n, 4))), joints, source="test")


def test_round_trip_is_exact(tmp_path):
    clip = random_clip()
    path = tmp_path / "clip.bvh"
    write_bvh(clip, path)
    back = read_bvh(path)
    assert back.fps == clip.fps and back.n_frames == clip.n_frames
    np.testing.assert_allclose(back.joints, clip.joints, atol=1e-6)
    np.testing.assert_allclose(back.root_pos, clip.root_pos, atol=1e-6)
    np.testing.assert_allclose(np.abs(np.sum(back.root_quat * clip.root_quat, axis=-1)), 1.0, atol=1e-9)
    assert back.meta["rig"] == "deixis" and not back.meta["retargeted"]


def test_export_is_y_up_metres_and_its_fk_matches_the_humanoid(tmp_path):
    """Blender sees what MuJoCo sees: pybvh's FK of the file equals the humanoid's FK."""
    from pybvh import read_bvh_file

    clip = random_clip(n=5, seed=1)
    path = tmp_path / "clip.bvh"
    write_bvh(clip, path)
    text = path.read_text()
    assert "ROOT pelvis" in text and "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" in text
    assert "OFFSET 0.000000 0.236000 0.000000" in text  # chest: 0.236 m up, up = +Y
    bvh = read_bvh_file(path, world_up="+y")
    pos = bvh.joint_positions() @ BVH_FROM_OURS  # back to Z up
    pose = clip.fk()
    h = humanoid()
    for i, name in enumerate(h.body_names):
        np.testing.assert_allclose(pos[:, bvh.joint_index[name]], pose.body_pos[:, i], atol=2e-6)


def test_reordered_channels_decode_exactly(tmp_path):
    """The same skeleton re-exported with other rotation orders still reads back without IK."""
    from pybvh import read_bvh_file, write_bvh_file

    clip = random_clip(n=20, seed=2)
    path = tmp_path / "clip.bvh"
    write_bvh(clip, path)
    bvh = read_bvh_file(path, world_up="+y").change_euler_order("XYZ")
    other = tmp_path / "xyz.bvh"
    write_bvh_file(bvh, other)
    assert "Xrotation Yrotation Zrotation" in other.read_text()
    back = read_bvh(other)
    assert not back.meta["retargeted"]
    np.testing.assert_allclose(back.joints, clip.joints, atol=1e-5)


def test_fps_resamples_and_write_is_atomic(tmp_path, monkeypatch):
    import pybvh

    clip = random_clip(n=13)
    path = tmp_path / "clip.bvh"
    write_bvh(clip, path)
    assert read_bvh(path, fps=30).n_frames == 4
    before = path.read_text()

    def fail_halfway(bvh, filepath, **kw):
        open(filepath, "w").write("HIERARCHY\nROOT pelvis\n")
        raise OSError("disk full")

    monkeypatch.setattr(pybvh, "write_bvh_file", fail_halfway)
    with pytest.raises(DeixisError, match="clip.bvh: cannot write \\(disk full\\)"):  # one line, not a traceback
        write_bvh(random_clip(n=3, seed=5), path)
    assert path.read_text() == before  # the old file is untouched and no temporary is left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.bvh"]


def test_upper_case_extension(tmp_path):
    clip = random_clip(n=3)
    write_bvh(clip, tmp_path / "CLIP.BVH")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["CLIP.BVH"]
    np.testing.assert_allclose(read_bvh(tmp_path / "CLIP.BVH").joints, clip.joints, atol=1e-6)


def _good_file(tmp_path):
    path = tmp_path / "good.bvh"
    write_bvh(random_clip(n=4), path)
    return path, path.read_text()


@pytest.mark.parametrize(
    "edit, problem",
    [
        (lambda t: t.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 2 Zrotation Xrotation", 1), "channel"),
        (lambda t: t.replace("\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n", "", 1), "CHANNELS"),
        (lambda t: t.replace("Frames: 4", "Frames: 6"), "declares 6 frames"),
        (lambda t: t.rsplit("\n", 2)[0] + "\n", "declares 4 frames"),
        (lambda t: t[: t.rindex("\n", 0, -1)] + "\n" + " ".join(["nan"] * len(t.split("\n")[-2].split())) + "\n",
         "NaN"),
        (lambda t: t.replace("Frame Time", "Frame Tim"), "frame time"),
        (lambda t: t.rsplit("\n", 2)[0] + "\n1 2 3\n", "malformed MOTION"),
        (lambda t: "", "ROOT"),
    ],
    ids=["missing-channel", "missing-channels-line", "too-few-frames", "too-many-lines", "nan", "no-frame-time",
         "short-line", "empty"],
)
def test_bad_files_raise_format_error(tmp_path, edit, problem):
    path, text = _good_file(tmp_path)
    path.write_text(edit(text))
    with pytest.raises(FormatError) as err:
        read_bvh(path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and problem.lower() in msg.lower(), msg
    assert "\n" not in msg


def test_missing_file(tmp_path):
    with pytest.raises(FormatError, match="no such file"):
        read_bvh(tmp_path / "absent.bvh")
