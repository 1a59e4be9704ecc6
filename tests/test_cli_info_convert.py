"""``deixis info`` and ``deixis convert`` on every format."""


import numpy as np
import pytest

from deixis import cli
from deixis.body import humanoid
from deixis.motion import MotionClip, Movement, SpeechEvent, Target
from deixis.motion import io
from deixis.motion.c3d import MarkerTake, write_c3d
from deixis.motion.npz import write_npz



def pointing_clip(n=121, fps=60.0):
    """Two seconds: the right arm rises forward and comes back, with a target and speech."""
    h = humanoid()
    t = np.arange(n) / fps
    joints = np.tile(h.rest_pose(), (n, 1))
    joints[:, h.joint("right_shoulder_y")] = -1.4 * np.sin(np.pi * t / t[-1]) ** 2
    root_pos, root_quat = h.standing_root()
    return MotionClip(fps, np.tile(root_pos, (n, 1)), np.tile(root_quat, (n, 1)), joints,
                      targets=[Target("t0", [1.5, -0.4, 1.6], onset=0.0)],
                      movements=[Movement("right", 0.1, 0.8, 1.3, 1.9, "t0")],
                      speech=[SpeechEvent(w, 0.3 + 0.2 * i, 0.45 + 0.2 * i) for i, w in enumerate("I want that one".split())],
                      source="test pointing clip")


def run_cli(capsys, *args):
    rc = cli.main([str(a) for a in args])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_info_summarises_a_clip_with_its_annotations(tmp_path, capsys):
    write_npz(pointing_clip(), tmp_path / "p.npz")
    rc, out, err = run_cli(capsys, "info", tmp_path / "p.npz")
    assert rc == 0 and err == ""
    assert "motion clip (deixis npz)" in out
    assert "121 at 60 fps, 2.000 s" in out
    assert "joints     28" in out
    assert "hand       right" in out
    assert "t0: (1.50, -0.40, 1.60) m, front_right_top" in out
    assert "right 0.10-1.90 s (rise 0.70 s" in out
    assert '"I want that one" (4 words' in out


def test_info_summarises_a_marker_take(tmp_path, capsys):
    positions = np.random.default_rng(0).normal(size=(50, 3, 3))
    positions[:10, 0] = np.nan
    write_c3d(MarkerTake(200.0, ["RFIN", "RELB", "HEAD"], positions), tmp_path / "m.c3d")
    rc, out, err = run_cli(capsys, "info", tmp_path / "m.c3d")
    assert rc == 0 and err == ""
    assert "marker take (C3D)" in out
    assert "50 at 200 Hz, 0.245 s" in out
    assert "3: RFIN, RELB, HEAD" in out
    assert "occluded   6.7% of samples" in out


def test_convert_npz_to_deepmimic_and_back_keeps_the_poses(tmp_path, capsys):
    clip = pointing_clip()
    write_npz(clip, tmp_path / "p.npz")
    rc, out, _ = run_cli(capsys, "convert", tmp_path / "p.npz", tmp_path / "p.txt")
    assert rc == 0 and "wrote" in out and "121 frames at 60 fps" in out
    assert "not written: 1 target(s), 1 movement(s), 4 speech event(s)" in out  # lossy, and says so
    rc, out, _ = run_cli(capsys, "convert", tmp_path / "p.txt", tmp_path / "back.npz")
    assert rc == 0
    back = io.load(tmp_path / "back.npz")
    np.testing.assert_allclose(back.joints, clip.joints, atol=1e-6)
    rc, out, _ = run_cli(capsys, "info", tmp_path / "p.txt")
    assert rc == 0 and "DeepMimic motion" in out and "121 at 60 fps" in out


def test_convert_resamples_with_fps(tmp_path, capsys):
    write_npz(pointing_clip(), tmp_path / "p.npz")
    rc, out, _ = run_cli(capsys, "convert", tmp_path / "p.npz", tmp_path / "p30.npz", "--fps", 30)
    assert rc == 0 and "61 frames at 30 fps" in out
    back = io.load(tmp_path / "p30.npz")
    assert back.fps == 30.0 and len(back.movements) == 1


def test_convert_marker_takes_between_c3d_and_npz(tmp_path, capsys):
    positions = np.random.default_rng(1).normal(size=(20, 2, 3))
    write_c3d(MarkerTake(100.0, ["a", "b"], positions), tmp_path / "m.c3d")
    rc, out, _ = run_cli(capsys, "convert", tmp_path / "m.c3d", tmp_path / "m.npz")
    assert rc == 0 and "20 frames, 2 markers at 100 Hz" in out
    rc, _, _ = run_cli(capsys, "convert", tmp_path / "m.npz", tmp_path / "again.c3d")
    assert rc == 0
    np.testing.assert_allclose(io.load(tmp_path / "again.c3d").positions, positions, atol=1e-6)


def test_convert_refuses_impossible_targets_without_writing(tmp_path, capsys):
    write_c3d(MarkerTake(100.0, ["a"], np.zeros((5, 1, 3))), tmp_path / "m.c3d")
    rc, _, err = run_cli(capsys, "convert", tmp_path / "m.c3d", tmp_path / "m.txt")
    assert rc == 2 and "marker take can be written as .c3d or .npz" in err
    write_npz(pointing_clip(), tmp_path / "p.npz")
    rc, _, err = run_cli(capsys, "convert", tmp_path / "p.npz", tmp_path / "p.abc")
    assert rc == 2 and "unknown file extension '.abc'" in err
    rc, _, err = run_cli(capsys, "convert", tmp_path / "p.npz", tmp_path / "p.npz")
    assert rc == 2 and "output is the input" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.c3d", "p.npz"]


def test_deepmimic_import_notes_reach_info_and_convert(tmp_path, capsys):
    clip = pointing_clip(n=5)
    from deixis.motion.deepmimic import deepmimic_frames

    frames = deepmimic_frames(clip)
    frames[:, 20] = -np.pi  # right knee fully folded: beyond our 160 deg
    (tmp_path / "k.txt").write_text('{"Loop": "none", "Frames": ' + str(frames.tolist()) + "}")
    rc, out, _ = run_cli(capsys, "info", tmp_path / "k.txt")
    assert rc == 0 and "note       right_knee clipped to [0, 160] deg in 5 frame(s)" in out
    rc, out, _ = run_cli(capsys, "convert", tmp_path / "k.txt", tmp_path / "k.npz")
    assert rc == 0 and "note: right_knee clipped" in out


def test_convert_to_bvh_and_back(tmp_path, capsys):
    clip = pointing_clip()
    write_npz(clip, tmp_path / "p.npz")
    rc, _, err = run_cli(capsys, "convert", tmp_path / "p.npz", tmp_path / "p.bvh")
    assert rc == 0, err
    rc, out, err = run_cli(capsys, "info", tmp_path / "p.bvh")
    assert rc == 0, err
    assert "motion clip (BVH)" in out and "121 at 60 fps" in out
    back = io.load(tmp_path / "p.bvh")
    wrist = humanoid().body("right_wrist")
    err_m = np.linalg.norm(back.fk().body_pos[:, wrist] - clip.fk().body_pos[:, wrist], axis=-1)
    assert err_m.max() < 0.03


def test_info_of_a_bundled_policy_gives_its_recipes_spread_over_seeds(capsys):
    """The shipped spread (benchmarks/seed_spread.py) reaches `deixis info`; a recipe without one says so."""
    import json

    from deixis.rl.policy import bundled_folder

    spread = json.loads((bundled_folder() / "seed_spread.json").read_text())["dm4"]
    rc, out, _ = run_cli(capsys, "info", "dm4")
    r_max = spread["over_seeds"]["r_max"]
    assert rc == 0 and f"{spread['seeds']} seeds of the recipe" in out
    assert (f"r_max     {r_max['mean']:.3f} ± {r_max['sd']:.3f} [{r_max['ci95'][0]:.3f}, {r_max['ci95'][1]:.3f}]; "
            f"this seed {spread['bundled_seed']['r_max']:.3f}") in out
    assert r_max["n"] == spread["seeds"] >= 3 and r_max["ci95"][0] < r_max["mean"] < r_max["ci95"][1]
    # a warm-started stage's seeds say that they are the stage's, from one start
    rc, out, _ = run_cli(capsys, "info", "context")
    assert rc == 0 and "how: its last stage" in out and "from the same start" in out
    rc, out, _ = run_cli(capsys, "info", "amp-fr")
    assert rc == 0 and "this seed only: the recipe's spread over seeds is not measured yet" in out


def test_info_of_a_warm_started_policy_says_what_it_started_from_and_how_its_targets_were_drawn(capsys):
    rc, out, _ = run_cli(capsys, "info", "anywhere-sphere")
    assert rc == 0
    assert "experiment anywhere-sphere (trained as anywhere-sphere-mirror-calm" in out
    assert ("started    from policy runs/anywhere-sphere-calm-more/policy_best.pt (204,800 samples, sha256 "
            "df63feddf3e89273)") in out
    assert "mirrored hand: left" in out
    assert "elevation -75..75 deg from the eye" in out
