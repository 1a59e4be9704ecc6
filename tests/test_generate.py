"""``deixis generate``: motion files from a policy, their annotations, the apex timed with --apex-at, and the
targets CSV (every error one line, nothing written)."""

import numpy as np
import pytest

from deixis import cli
from deixis.analysis.segment import segment_clip
from deixis.body import humanoid
from deixis.outputs.gestures import Request, _analysis_padded, after_onset, generate, measure_phases, qpos_clip
from deixis.motion import io
from deixis.rl.policy import load_policy

POLICY = "amp-fr"
TARGET = (2.0, -1.0, 1.2)


def run_cli(capsys, *args):
    rc = cli.main([str(a) for a in args])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def policy():
    return load_policy(POLICY)


@pytest.fixture(scope="module")
def timed(policy):
    """One motion toward TARGET with its apex at 1.8 s, and the plain rollout's motion."""
    [result] = generate(policy, [Request("that", np.array(TARGET), "right", 1.8)], 2.4)
    return result


def test_the_motion_is_the_rollout_after_rest(policy, timed):
    from deixis.evaluation.single import point

    _, roll = point(policy, np.array(TARGET), "right", 2.4)
    rollout = qpos_clip(roll.qpos[0])
    clip = timed.clip
    rest = int(round(timed.rest_s * clip.fps))
    assert clip.n_frames == rest + rollout.n_frames and rest > 0
    np.testing.assert_allclose(clip.qpos()[rest:], rollout.qpos(), atol=1e-12)
    np.testing.assert_allclose(clip.qpos()[:rest], np.tile(rollout.qpos()[0], (rest, 1)), atol=1e-12)
    assert clip.targets[0].onset == pytest.approx(timed.rest_s)


def test_apex_lands_within_a_tenth_of_a_second(timed):
    assert timed.apex_s == pytest.approx(1.8, abs=0.1)
    assert abs(timed.apex_error_s) <= 0.5 / timed.clip.fps + 1e-9  # whole frames of rest: half a frame at most
    assert timed.apex_s == pytest.approx(timed.rest_s + timed.rise_time_s, abs=1.5 / timed.clip.fps)
    # Measured again on the written motion with the same definition.
    assert measure_phases(timed.clip, "right")["apex"] == pytest.approx(timed.apex_s)


def test_a_long_hold_keeps_its_movement(policy):
    """A motion that holds its point far longer than it rests (a long --duration) is still read as one
    movement from rest: the segmenter takes the rest position from the lowest tenth of the frames, which the
    held point once outnumbered (a 14 s `generate` of the default policy found no movement)."""
    from deixis.evaluation.single import point

    _, roll = point(policy, np.array(TARGET), "right", 2.4)
    short = qpos_clip(roll.qpos[0])
    hold = np.concatenate([np.arange(short.n_frames), np.full(20 * int(short.fps), short.n_frames - 1)])
    long = short.__class__(short.fps, short.root_pos[hold], short.root_quat[hold], short.joints[hold])
    assert long.duration > 20
    expected = measure_phases(short, "right")
    assert expected is not None and expected["apex"] is not None
    held = measure_phases(long, "right")
    assert held is not None, "no movement found in the long hold"
    assert held["apex"] == pytest.approx(expected["apex"])


def test_npz_carries_target_phases_and_the_angle_curve(tmp_path, capsys):
    out = tmp_path / "that.npz"
    rc, text, err = run_cli(capsys, "generate", "--target", *TARGET, "--apex-at", 1.8, "--policy", POLICY, "--out", out)
    assert rc == 0, err
    assert "apex at 1.8" in text and "error +0.0" in text or "error -0.0" in text
    clip = io.load(out)
    assert clip.fps == 30 and np.allclose(clip.targets[0].position, TARGET)
    meta = clip.meta
    assert len(meta["pointing_angle_deg"]) == clip.n_frames and meta["pointing_rule"] == "forearm"
    assert meta["apex_at_s"] == 1.8 and abs(meta["apex_error_s"]) <= 0.1 and meta["policy"] == POLICY
    # The phases are where our segmentation finds them on the file, none before the target's onset.
    phases, onset = meta["phases"], clip.targets[0].onset
    assert phases == after_onset(measure_phases(clip, "right"), onset)
    padded, pad = _analysis_padded(clip)
    [m] = [m for m in segment_clip(padded).movements if m.hand == "right"]
    assert phases["start"] == pytest.approx(max(onset, m.start - pad / clip.fps), abs=1e-6)
    assert phases["apex"] <= (phases["rise_end"] or clip.duration) + 1e-9
    [movement] = clip.movements
    assert movement.hand == "right" and movement.rise_end == pytest.approx(phases["apex"])
    assert movement.target_id == clip.targets[0].id
    # The angle curve is the forearm's angle off the target, falling as the arm rises.
    angle = np.array(meta["pointing_angle_deg"])
    apex = int(round(phases["apex"] * clip.fps))
    assert angle[apex] < angle[0] - 20
    rc, text, _ = run_cli(capsys, "info", out)
    assert rc == 0 and "-> that" in text


def test_the_npz_speaks_the_policys_rule(tmp_path, capsys):
    """anywhere aims by the eye-fingertip rule: the npz names it, its angle curve is that rule's (near 0 in the
    hold, where the forearm's misses by tens of degrees), both curves are stored, no phase starts before the
    target's onset, `deixis view --clip` draws that rule's ray and `deixis info` says why a target is bottom."""
    from deixis.outputs.live import ClipPlayback

    out = tmp_path / "eye.npz"
    rc, _, err = run_cli(capsys, "generate", "--target", 2.0, -0.9, 1.3, "--apex-at", 1.2, "--policy", "anywhere",
                         "--out", out)
    assert rc == 0, err
    clip = io.load(out)
    meta = clip.meta
    assert meta["pointing_rule"] == "eye_fingertip"
    curves = meta["pointing_angle_deg_by_rule"]
    assert set(curves) == {"forearm", "eye_fingertip"}
    assert meta["pointing_angle_deg"] == curves["eye_fingertip"]
    assert curves["eye_fingertip"][-1] < 10 < 20 < curves["forearm"][-1]
    onset = clip.targets[0].onset
    assert onset > 0.5 and all(v is None or v >= onset - 1e-9 for v in meta["phases"].values())
    assert clip.movements[0].start >= onset - 1e-9
    assert ClipPlayback(clip, "eye").rule == "eye_fingertip"
    rc, text, _ = run_cli(capsys, "info", out)
    assert "front_right_bottom (z 1.30 m < shoulders 1.37 m)" in text and "rule       eye_fingertip" in text


@pytest.mark.parametrize("ext,fps,atol", [(".bvh", 30, 1e-4), (".bvh", 60, 1e-4), (".txt", 30, 1e-6), (".txt", 120, 1e-6)])
def test_each_format_round_trips(tmp_path, ext, fps, atol, capsys):
    """A BVH or DeepMimic file reads back as the npz written with the same flags: frames, fps, joint angles and
    root within the format's precision."""
    flags = ["--target", *TARGET, "--apex-at", 1.8, "--fps", fps, "--policy", POLICY]
    for out in (tmp_path / f"m{ext}", tmp_path / "ref.npz"):
        rc, _, err = run_cli(capsys, "generate", *flags, "--out", out)
        assert rc == 0, err
    back, ref = io.load(tmp_path / f"m{ext}"), io.load(tmp_path / "ref.npz")
    assert back.fps == pytest.approx(fps) and ref.fps == fps
    assert back.n_frames == ref.n_frames
    expected = ref.joints
    if ext == ".txt":  # the DeepMimic reader clips hinge angles to the joint ranges, which the simulation's soft
        expected = humanoid().clip_to_range(expected)  # limits let the character pass by under a degree
        assert np.abs(expected - ref.joints).max() < np.radians(1.5)
    np.testing.assert_allclose(back.joints, expected, atol=atol)
    np.testing.assert_allclose(back.root_pos, ref.root_pos, atol=max(atol, 1e-6))
    np.testing.assert_allclose(np.abs(np.sum(back.root_quat * ref.root_quat, axis=1)), 1.0, atol=1e-6)


def test_the_generated_file_plays(tmp_path, capsys):
    from deixis.outputs.live import ClipPlayback

    out = tmp_path / "play.npz"
    run_cli(capsys, "generate", "--target", *TARGET, "--policy", POLICY, "--out", out)
    playback = ClipPlayback(io.load(out), "play")
    frames = [playback.step() for _ in range(10)]
    assert all(q.shape == (35,) and np.all(np.isfinite(q)) for q in frames)
    assert playback._movement() is not None


def test_too_early_an_apex_is_refused_with_the_earliest(tmp_path, capsys):
    out = tmp_path / "early.npz"
    rc, _, err = run_cli(capsys, "generate", "--target", *TARGET, "--apex-at", 0.3, "--policy", POLICY, "--out", out)
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "earliest possible --apex-at is" in err and not out.exists()


def test_existing_output_needs_force(tmp_path, capsys):
    out = tmp_path / "x.bvh"
    out.write_text("old")
    rc, _, err = run_cli(capsys, "generate", "--target", *TARGET, "--policy", POLICY, "--out", out)
    assert rc == 2 and "--force" in err and out.read_text() == "old"
    rc, _, err = run_cli(capsys, "generate", "--target", *TARGET, "--policy", POLICY, "--out", out, "--force")
    assert rc == 0, err
    assert io.load(out).n_frames > 10


@pytest.mark.parametrize("args,message", [
    (("--duration", 0.1), "--duration must be over"),
    (("--duration", 61), "--duration must be over"),
    (("--fps", 0.5), "--fps must be between"),
    (("--apex-at", -1), "--apex-at must be over"),
    (("--format", "bvh"), "--format applies to --targets"),
])
def test_bad_flags_are_one_line(tmp_path, capsys, args, message):
    out = tmp_path / "x.npz"
    rc, _, err = run_cli(capsys, "generate", "--target", *TARGET, "--out", out, *args)
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1 and not out.exists()


def test_an_unknown_extension_is_refused(tmp_path, capsys):
    rc, _, err = run_cli(capsys, "generate", "--target", *TARGET, "--out", tmp_path / "x.c3d")
    assert rc == 2 and ".npz, .bvh, .txt" in err


def test_targets_csv_writes_one_file_per_row(tmp_path, capsys):
    csv = tmp_path / "targets.csv"
    csv.write_bytes("\ufeffname,x,y,z,hand,apex_at\nthat,2,-1,1.2,,2.0\nthere,1.5,1.5,1.0,left,\n".encode())
    out = tmp_path / "out"
    rc, text, err = run_cli(capsys, "generate", "--targets", csv, "--apex-at", 2.5, "--format", "txt",
                            "--policy", POLICY, "--out", out)
    assert rc == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["that.txt", "there.txt"]
    assert "within 0.1 s: 100%" in text
    assert "asked 2.000 s" in text and "asked 2.500 s" in text
    for name in ("that", "there"):
        assert io.load(out / f"{name}.txt").fps == 30
    rc, _, err = run_cli(capsys, "generate", "--targets", csv, "--format", "txt", "--policy", POLICY, "--out", out)
    assert rc == 2 and "2 of the files exist" in err and "--force" in err


@pytest.mark.parametrize("text,message", [
    ("name,x,y\na,1,2\n", "missing column(s) z"),
    ("name,x,y,z,x\na,1,2,1,1\n", "line 1: column(s) x appear more than once"),
    ("name,x,y,z\na,2,one,1\n", "line 2: y 'one' is not a number"),
    ("name,x,y,z\na,2,-1,1\nb,2,1,1\na,3,1,1\n", "line 4: duplicate name 'a'"),
    ("name,x,y,z\na,2,-1,1\nA,3,1,1\n", "line 3: duplicate name 'A'"),
    ("name,x,y,z,hand\na,2,-1,1,both\n", "line 2: hand 'both'"),
    ("name,x,y,z\n../up,2,-1,1\n", "line 2: name '../up' is not usable as a file name"),
    ("name,x,y,z\na,2,-1,1,7\n", "line 2: 5 values but the header has 4 columns"),
    ("name,x,y,z\na,0.1,0,1\n", "line 2: target 'a' (0.1, 0, 1) is inside the character"),
    ("name,x,y,z\na,2000,0,1\n", "line 2: target 'a' (2000, 0, 1) is over 20 m away"),
    ("name,x,y,z,apex_at\na,2,-1,1,-2\n", "line 2: apex_at -2 s of 'a' must be over 0"),
    ("name,x,y,z\n", "has no rows"),
])
def test_csv_errors_are_one_line_and_write_nothing(tmp_path, capsys, text, message):
    csv = tmp_path / "targets.csv"
    csv.write_text(text)
    out = tmp_path / "out"
    rc, _, err = run_cli(capsys, "generate", "--targets", csv, "--policy", POLICY, "--out", out)
    assert rc == 2, err
    assert message in err and len(err.strip().splitlines()) == 1 and str(csv) in err
    assert not out.exists() or not any(out.iterdir())


def test_a_row_whose_apex_is_too_early_writes_nothing(tmp_path, capsys):
    csv = tmp_path / "targets.csv"
    csv.write_text("name,x,y,z,apex_at\nfine,2,-1,1.2,2.5\nearly,1.5,1.5,1.0,0.2\n")
    out = tmp_path / "out"
    rc, _, err = run_cli(capsys, "generate", "--targets", csv, "--policy", POLICY, "--out", out)
    assert rc == 2 and f"{csv}: line 3: early: apex_at 0.2 s is too early" in err
    assert not out.exists() or not any(out.iterdir())


def test_a_failed_write_removes_what_the_run_wrote(tmp_path, capsys, monkeypatch):
    from deixis.motion import io as motion_io

    csv = tmp_path / "targets.csv"
    csv.write_text("name,x,y,z\na,2,-1,1.2\nb,1.5,1.5,1.0\n")
    out = tmp_path / "out"
    real = motion_io.save
    calls = []

    def failing(obj, path):
        calls.append(path)
        if len(calls) == 2:
            raise OSError("disk full")
        real(obj, path)

    monkeypatch.setattr(motion_io, "save", failing)
    rc, _, err = run_cli(capsys, "generate", "--targets", csv, "--policy", POLICY, "--out", out)
    assert rc == 2 and "disk full" in err
    assert len(calls) == 2 and not any(out.iterdir())
