"""Round trips and conventions of the npz, DeepMimic and C3D formats, and load/save by extension."""

import json

import numpy as np
import pytest

from deixis import transforms as tf
from deixis.body import N_JOINTS, humanoid
from deixis.errors import DeixisError, FormatError
from deixis.motion import MotionClip, Movement, SpeechEvent, Target
from deixis.motion import io
from deixis.motion.c3d import MarkerTake, read_c3d, write_c3d
from deixis.motion.deepmimic import FRAME_LENGTH, _layout, read_deepmimic, write_deepmimic
from deixis.motion.npz import FORMAT_VERSION, read_npz, write_npz


def random_clip(n=30, fps=120.0, seed=0, margin=0.02):
    """Joints anywhere inside their ranges (a little off the limits), a wandering root, full annotations."""
    h = humanoid()
    rng = np.random.default_rng(seed)
    lo, hi = h.joint_ranges[:, 0] + margin, h.joint_ranges[:, 1] - margin
    joints = rng.uniform(lo, hi, size=(n, N_JOINTS))
    root_pos = rng.normal(size=(n, 3)) * 0.2 + [0, 0, 0.89]
    root_quat = tf.normalize(rng.normal(size=(n, 4)))
    return MotionClip(fps, root_pos, root_quat, joints,
                      targets=[Target("t0", [1.2, -0.5, 1.4], onset=0.05)],
                      movements=[Movement("right", 0.01, 0.1, 0.15, 0.2, "t0")],
                      speech=[SpeechEvent("I", 0.0, 0.02), SpeechEvent("want", 0.03, 0.08)],
                      source="synthetic test", meta={"take": 7, "tags": ["a", "b"], "gain": np.float64(0.5)})


def same_rotation(q1, q2):
    return np.abs(np.abs(np.sum(q1 * q2, axis=-1)) - 1).max()


def random_take(n=40, m=4, seed=1):
    rng = np.random.default_rng(seed)
    positions = rng.normal(size=(n, m, 3))
    positions[5:9, 1] = np.nan  # an occluded stretch
    return MarkerTake(100.0, [f"M{i}" for i in range(m)], positions, source="test")


# ----- native npz ---------------------------------------------------------------------------------
def test_npz_round_trip_is_exact_with_annotations(tmp_path):
    clip = random_clip()
    write_npz(clip, tmp_path / "c.npz")
    back = read_npz(tmp_path / "c.npz")
    assert back.fps == clip.fps and back.source == clip.source
    np.testing.assert_array_equal(back.joints, clip.joints)
    np.testing.assert_array_equal(back.root_pos, clip.root_pos)
    np.testing.assert_array_equal(back.root_quat, clip.root_quat)
    assert [t.to_dict() for t in back.targets] == [t.to_dict() for t in clip.targets]
    assert [m.to_dict() for m in back.movements] == [m.to_dict() for m in clip.movements]
    assert back.speech == clip.speech
    assert back.meta == {"take": 7, "tags": ["a", "b"], "gain": 0.5}


def test_npz_layout_carries_version_and_json_metadata(tmp_path):
    write_npz(random_clip(), tmp_path / "c.npz")
    with np.load(tmp_path / "c.npz", allow_pickle=False) as data:
        assert int(data["format_version"]) == FORMAT_VERSION == 1
        assert str(data["kind"]) == "motion_clip"
        meta = json.loads(str(data["metadata"]))
        assert meta["movements"][0]["hand"] == "right"
        assert tuple(data["joint_names"]) == humanoid().joint_names


def test_npz_round_trips_marker_takes_with_occlusions(tmp_path):
    take = random_take()
    write_npz(take, tmp_path / "m.npz")
    back = read_npz(tmp_path / "m.npz")
    assert isinstance(back, MarkerTake) and back.labels == take.labels and back.rate == 100.0
    np.testing.assert_array_equal(back.positions, take.positions)  # NaN in the same places


def test_npz_refuses_metadata_it_cannot_store(tmp_path):
    clip = random_clip().with_meta(bad=object())
    with pytest.raises(DeixisError, match="metadata"):
        write_npz(clip, tmp_path / "c.npz")
    assert list(tmp_path.iterdir()) == []


# ----- DeepMimic ----------------------------------------------------------------------------------
def test_deepmimic_round_trip_recovers_joints_root_and_fk(tmp_path):
    clip = random_clip(n=40)
    write_deepmimic(clip, tmp_path / "m.txt")
    back = read_deepmimic(tmp_path / "m.txt")
    assert back.fps == 120.0 and back.n_frames == clip.n_frames
    np.testing.assert_allclose(back.joints, clip.joints, atol=1e-6)
    np.testing.assert_allclose(back.root_pos, clip.root_pos, atol=1e-8)
    assert same_rotation(back.root_quat, clip.root_quat) < 1e-8
    np.testing.assert_allclose(back.fk().body_pos, clip.fk().body_pos, atol=1e-6)
    assert "import_notes" not in back.meta  # nothing was clipped


def test_deepmimic_file_is_y_up_json_of_44_number_frames(tmp_path):
    h = humanoid()
    root_pos, root_quat = h.standing_root()
    clip = MotionClip(30.0, np.tile(root_pos, (3, 1)), np.tile(root_quat, (3, 1)), np.zeros((3, N_JOINTS)),
                      meta={"deepmimic_loop": "wrap"})
    write_deepmimic(clip, tmp_path / "m.txt")
    doc = json.loads((tmp_path / "m.txt").read_text())
    assert doc["Loop"] == "wrap" and len(doc["Frames"]) == 3
    frame = np.array(doc["Frames"][0])
    assert len(frame) == FRAME_LENGTH == 44
    assert frame[0] == pytest.approx(1 / 30)
    np.testing.assert_allclose(frame[1:4], [0.0, 0.89, 0.0], atol=1e-9)  # height on DeepMimic's y
    np.testing.assert_allclose(frame[4:8], [1, 0, 0, 0], atol=1e-9)  # facing +x in both conventions
    assert read_deepmimic(tmp_path / "m.txt").meta["deepmimic_loop"] == "wrap"


def dm_frame(**joints):
    """A standing DeepMimic frame with some joints set (quaternions w x y z, hinge angles in rad)."""
    frame = np.zeros(FRAME_LENGTH)
    frame[0], frame[2], frame[4] = 1 / 30, 0.89, 1.0
    for name, col, idx in _layout():
        if len(idx) == 3:
            frame[col] = 1.0
        if name in joints:
            frame[col : col + len(joints[name])] = joints[name]
    return frame.tolist()


def write_frames(path, frames, loop="none"):
    path.write_text(json.dumps({"Loop": loop, "Frames": frames}))
    return path


def test_deepmimic_axes_put_a_raised_arm_in_front_and_bent_knee_behind(tmp_path):
    # In DeepMimic (y up, z right) +90 deg about z swings the hanging arm forward; -90 deg bends the knee.
    quarter_z = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]
    frames = [dm_frame(right_shoulder=quarter_z, left_knee=[-np.pi / 2], left_elbow=[np.pi / 2])] * 2
    clip = read_deepmimic(write_frames(tmp_path / "a.txt", frames))
    h = humanoid()
    pose = clip.fk()
    shoulder = pose.body_pos[0, h.body("right_shoulder")]
    wrist = pose.body_pos[0, h.body("right_wrist")]
    np.testing.assert_allclose(wrist - shoulder, [0.275 + 0.259, 0.0, 0.0], atol=1e-9)
    knee, ankle = pose.body_pos[0, h.body("left_knee")], pose.body_pos[0, h.body("left_ankle")]
    np.testing.assert_allclose(ankle - knee, [-0.41, 0.0, 0.0], atol=1e-9)
    assert clip.joints[0, h.joint("left_knee")] == pytest.approx(np.pi / 2)
    assert clip.joints[0, h.joint("left_elbow")] == pytest.approx(np.pi / 2)
    elbow, lwrist = pose.body_pos[0, h.body("left_elbow")], pose.body_pos[0, h.body("left_wrist")]
    assert (lwrist - elbow)[0] == pytest.approx(0.259)  # the forearm flexes forwards


def test_deepmimic_import_clips_to_joint_ranges_with_a_note(tmp_path):
    # DeepMimic allows the knee to 180 deg; ours stops at 160 deg.
    frames = [dm_frame(right_knee=[-np.pi])] * 2
    clip = read_deepmimic(write_frames(tmp_path / "k.txt", frames))
    assert clip.joints[0, humanoid().joint("right_knee")] == pytest.approx(np.deg2rad(160))
    notes = clip.meta["import_notes"]
    assert len(notes) == 1 and "right_knee clipped" in notes[0] and "2 frame(s)" in notes[0]


def test_deepmimic_uneven_durations_are_resampled(tmp_path):
    frames = [dm_frame() for _ in range(4)]
    for f, d in zip(frames, [0.1, 0.2, 0.1, 0.1]):
        f[0] = d
    frames[3][1] = 0.4  # root x moves at the last frame, 0.4 s in
    clip = read_deepmimic(write_frames(tmp_path / "u.txt", frames))
    assert clip.fps == 10.0 and clip.n_frames == 5
    np.testing.assert_allclose(clip.root_pos[:, 0], [0, 0, 0, 0, 0.4], atol=1e-12)
    assert any("resampled" in n for n in clip.meta["import_notes"])


# ----- C3D ----------------------------------------------------------------------------------------
def test_c3d_round_trip_keeps_labels_rate_and_occlusions(tmp_path):
    take = random_take()
    write_c3d(take, tmp_path / "m.c3d")
    back = read_c3d(tmp_path / "m.c3d")
    assert back.labels == take.labels and back.rate == 100.0 and back.n_frames == 40
    np.testing.assert_array_equal(np.isnan(back.positions), np.isnan(take.positions))
    np.testing.assert_allclose(back.positions, take.positions, atol=1e-6, equal_nan=True)  # float32 millimetres
    assert back.meta["c3d_units"] == "mm"


@pytest.mark.parametrize("unit, scale", [("m", 1.0), ("cm", 0.01), ("mm", 0.001)])
def test_c3d_units_are_converted_to_metres(tmp_path, unit, scale):
    import ezc3d

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [50.0]
    c["parameters"]["POINT"]["LABELS"]["value"] = ["head"]
    c.add_parameter("POINT", "UNITS", [unit])
    points = np.ones((4, 1, 3))
    points[:3, 0, :] = np.array([[100.0, 200.0, 300.0]]).T
    c["data"]["points"] = points
    c.write(str(tmp_path / "u.c3d"))
    take = read_c3d(tmp_path / "u.c3d")
    np.testing.assert_allclose(take.marker("head")[0], np.array([100.0, 200.0, 300.0]) * scale, rtol=1e-6)


def test_marker_lookup_names_the_available_labels():
    take = random_take()
    np.testing.assert_array_equal(take.marker("M2"), take.positions[:, 2])
    with pytest.raises(DeixisError, match="available: M0, M1, M2, M3"):
        take.marker("RFIN")


# ----- dispatch by extension ----------------------------------------------------------------------
@pytest.mark.parametrize("ext", [".npz", ".txt", ".json"])
def test_io_round_trips_clips_by_extension(tmp_path, ext):
    clip = random_clip(n=12)
    io.save(clip, tmp_path / f"c{ext}")
    back = io.load(tmp_path / f"c{ext}")
    assert isinstance(back, MotionClip)
    np.testing.assert_allclose(back.joints, clip.joints, atol=1e-6)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"c{ext}"]  # no temporary files left


@pytest.mark.parametrize("ext", [".npz", ".c3d"])
def test_io_round_trips_marker_takes_by_extension(tmp_path, ext):
    take = random_take()
    io.save(take, tmp_path / f"m{ext}")
    back = io.load(tmp_path / f"m{ext}")
    assert isinstance(back, MarkerTake)
    np.testing.assert_allclose(back.positions, take.positions, atol=1e-6, equal_nan=True)


def test_io_rejects_unknown_extensions_and_mismatched_kinds(tmp_path):
    with pytest.raises(DeixisError, match="supported: .npz, .bvh, .txt, .json, .c3d"):
        io.save(random_clip(), tmp_path / "c.fbx")
    with pytest.raises(DeixisError, match="marker take"):
        io.save(random_take(), tmp_path / "m.txt")
    with pytest.raises(DeixisError, match="C3D holds marker"):
        io.save(random_clip(), tmp_path / "c.c3d")
    with pytest.raises(FormatError, match="no such file"):
        io.load(tmp_path / "missing.npz")
    assert list(tmp_path.iterdir()) == []


def test_a_c3d_with_a_repeated_label_says_what_it_renamed(tmp_path):
    import ezc3d

    from deixis.errors import GuessWarning

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [50.0]
    c["parameters"]["POINT"]["LABELS"]["value"] = ["RFIN", "LFIN", "RFIN"]
    c.add_parameter("POINT", "UNITS", ["mm"])
    points = np.ones((4, 3, 5))
    points[:3] = np.arange(45, dtype=float).reshape(3, 3, 5)
    c["data"]["points"] = points
    c.write(str(tmp_path / "d.c3d"))
    with pytest.warns(GuessWarning, match=r"repeats 1 label\(s\); the later ones are renamed \(RFIN -> RFIN_1\)"):
        take = read_c3d(tmp_path / "d.c3d")
    assert take.labels == ["RFIN", "LFIN", "RFIN_1"]
