"""A hostile tester's probes, each through the real CLI: every bad input is refused with a non-zero exit and
exactly ONE line on stderr (``deixis: error: ...``, no traceback), and leaves nothing behind -- no output, no
temporary file, no partial run folder, an existing file byte-identical. Beside them, the positive cases of the
fixes: ``--force`` replaces, a BOM CSV imports, ``analyze --write-back`` writes and the default does not."""

from __future__ import annotations

import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from analysis_fixtures import pointing_take
from contract import assert_one_line_error, src_env, tiny_clip, tree
from deixis import cli
from deixis.dataset import Dataset
from deixis.motion.clip import Movement, Target
from deixis.motion.npz import write_npz

LINUX = sys.platform.startswith("linux")
on_linux = pytest.mark.skipif(not LINUX, reason="/proc is the unwritable location of these probes")
TARGET = ["--target", "1.5", "-0.5", "1.4"]


# ----- helpers ------------------------------------------------------------------------------------
def run_cli(capsys, *args) -> tuple[int, str, str]:
    try:
        rc = cli.main([str(a) for a in args])
    except SystemExit as exit_:  # argparse: a bad flag
        rc = exit_.code
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


@pytest.fixture
def no_work(monkeypatch):
    """Make loading a policy or rendering fail loudly: a refusal must come before either."""
    def forbidden(*args, **kwargs):
        raise AssertionError("the command started the expensive work before refusing")

    import deixis.outputs.render
    import deixis.rl.policy

    monkeypatch.setattr(deixis.rl.policy, "load_policy", forbidden)
    monkeypatch.setattr(deixis.outputs.render, "MotionRenderer", forbidden)


def recordings(tmp_path: Path, targets: str, transcript: str | None = None, bom: bool = False) -> Path:
    """A folder to import: take1.npz (a 2 s still clip), targets.csv, and optionally words.csv."""
    src = tmp_path / "rec"
    src.mkdir()
    write_npz(tiny_clip(61), src / "take1.npz")
    (src / "targets.csv").write_bytes((b"\xef\xbb\xbf" if bom else b"") + targets.encode())
    if transcript is not None:
        (src / "words.csv").write_text(transcript)
    return src


GOOD_TARGETS = "take,target_id,x,y,z,onset\ntake1,t1,1.5,-0.5,1.4,0.5\n"
WORDS = "take,word,start,end\n"


def tiny_dataset(root: Path) -> Path:
    """A one-take dataset with one right-hand movement the analysis finds."""
    m = Movement("right", 0.5, 1.2, 1.6, 2.3, "t1")
    clip = pointing_take(3.0, [m], targets=[Target("t1", np.array([1.5, -0.5, 1.4]), 0.3)])
    ds = Dataset.create(root, name="tiny")
    ds.add_take("take1", clip, "single")
    ds.save()
    return root


# ----- probes: each builds its inputs in tmp_path and returns (argv, a phrase of the message) ---------------
def _convert_existing(ext):
    def build(p):
        write_npz(tiny_clip(), p / "x.npz")
        (p / f"existing{ext}").write_bytes(b"the user's file")
        return ["convert", p / "x.npz", p / f"existing{ext}"], "exists; choose another name or pass --force"
    return build


def _with_clip(argv, phrase):
    def build(p):
        write_npz(tiny_clip(), p / "x.npz")
        return [a if a != "X" else p / "x.npz" for a in argv], phrase
    return build


def _render(extra, phrase, files=()):
    def build(p):
        for name in files:
            (p / name).write_bytes(b"the user's file")
        return ["render", "dm4", *TARGET, *[str(p / a[1:]) if a.startswith("@") else a for a in extra]], phrase
    return build


def _train(yaml_text, phrase):
    def build(p):
        (p / "cfg.yaml").write_text(yaml_text)
        return ["train", p / "cfg.yaml", "--out", p / "run", "--no-progress"], phrase
    return build


def _import(targets, phrase, transcript=None):
    def build(p):
        src = recordings(p, targets, transcript)
        return ["data", "import", src, "--out", p / "ds"], phrase
    return build


def _with_dataset(argv, phrase):
    def build(p):
        tiny_dataset(p / "ds")
        return [p / "ds" if a == "DS" else a for a in argv], phrase
    return build


def _policy_file(p):
    (p / "x.pt").write_bytes(os.urandom(64) + b"\x80\x02}q\x00." * 4)
    return ["point", *TARGET, "--policy", p / "x.pt"], "x.pt: not a deixis policy file ("


def _pickled_module(p):
    import torch

    torch.save(torch.nn.Linear(2, 2), p / "m.pt")
    return ["point", *TARGET, "--policy", p / "m.pt"], "m.pt: not a deixis policy file (it stores Python objects"


# ----- files of the data-import and conversion probes (also mutated by the fuzz suite) ------------------
MARKERS = "time,RFIN.X,RFIN.Y,RFIN.Z,RHAND.X,RHAND.Y,RHAND.Z\n"


def marker_csv_text(rows: int = 60, rate: float = 30.0, scale: float = 1.0, times=None) -> str:
    """A marker CSV of two markers standing still at hand height (metres times ``scale``)."""
    times = [i / rate for i in range(rows)] if times is None else times
    lines = [f"{t:g},{0.3 * scale:g},{-0.2 * scale:g},{1.0 * scale:g},{0.25 * scale:g},{-0.2 * scale:g},"
             f"{1.0 * scale:g}" for t in times]
    return MARKERS + "\n".join(lines) + "\n"


def marker_recordings(root: Path, text: str, targets: str = "take,target_id,x,y,z\ntake1,t1,1.5,-0.5,1.4\n") -> Path:
    src = root / "rec"
    src.mkdir()
    (src / "take1.csv").write_text(text)
    (src / "targets.csv").write_text(targets)
    return src


def bvh_text(edit=None) -> str:
    """The deixis rig's BVH of a still clip, with ``edit(lines) -> lines`` applied."""
    import tempfile

    from deixis.motion.bvh import write_bvh

    with tempfile.TemporaryDirectory() as tmp:
        write_bvh(tiny_clip(), Path(tmp) / "x.bvh")
        lines = (Path(tmp) / "x.bvh").read_text().splitlines()
    return "\n".join(edit(lines) if edit else lines) + "\n"


def _replace_line(prefix: str, new: str, which: int = 0):
    def edit(lines):
        hits = [i for i, ln in enumerate(lines) if ln.strip().startswith(prefix)]
        lines[hits[which]] = lines[hits[which]].split(prefix)[0] + new
        return lines
    return edit


def _drop_line(text: str, which: int = -1):
    def edit(lines):
        hits = [i for i, ln in enumerate(lines[: lines.index("MOTION")]) if ln.strip() == text]
        del lines[hits[which]]
        return lines
    return edit


def c3d_bytes(frames: int = 100) -> bytes:
    import tempfile

    from deixis.motion.c3d import MarkerTake, write_c3d

    take = MarkerTake(100.0, ["RFIN", "RHAND"], np.random.default_rng(0).normal(size=(frames, 2, 3)))
    with tempfile.TemporaryDirectory() as tmp:
        write_c3d(take, Path(tmp) / "x.c3d")
        return (Path(tmp) / "x.c3d").read_bytes()


def c3d_with_dimensions(ndims: int) -> bytes:
    """A C3D file whose FORCE_PLATFORM:CAL_MATRIX claims ``ndims`` dimensions (ezc3d crashed on 128)."""
    data = bytearray(c3d_bytes(40))
    at = data.index(b"CAL_MATRIX") + len(b"CAL_MATRIX") + 3  # the offset word, the type, then the dimensions
    data[at] = ndims
    return bytes(data)


def _convert_file(name: str, content, phrase: str, *flags: str):
    def build(p):
        data = content() if callable(content) else content
        (p / name).write_bytes(data if isinstance(data, bytes) else data.encode())
        return ["convert", p / name, p / "out.npz", *flags], phrase
    return build


def _import_markers(text: str, phrase: str, *flags: str, targets: str | None = None):
    def build(p):
        src = marker_recordings(p, text, *([targets] if targets else []))
        return ["data", "import", src, "--out", p / "ds", *flags], phrase
    return build


def _generate_csv(text: str, phrase: str):
    def build(p):
        (p / "t.csv").write_text(text)
        return ["generate", "--targets", p / "t.csv", "--out", p / "g"], phrase
    return build


LIMIT = "over the limit of"
HUGE_LIST = ",".join(f"{0.5 + i * 0.001:g}" for i in range(2000))
ALIAS_BOMB = ("description: &a [" + ",".join(['"lol"'] * 9) + "]\nsim:\n"
              + "".join(f"  w_{c}: &{c} [" + ",".join([f"*{p}"] * 9) + "]\n" for p, c in zip("abcdefgh", "bcdefghi")))


PROBES = {
    # sizes implied by flags, configs and files: bounded before anything is allocated (deixis.limits)
    "sweep_azimuth_step_tiny": lambda p: (["sweep", "dm4", "--azimuth-step", "0.001", "--out", p / "sw"],
                                          "3,240,000 targets, over the limit of 5,000"),
    "sweep_many_heights": lambda p: (["sweep", "dm4", "--heights", HUGE_LIST, "--out", p / "sw"], LIMIT),
    "sweep_heights_nan": lambda p: (["sweep", "dm4", "--heights", "nan", "--out", p / "sw"], "finite numbers"),
    "evaluate_referential_targets": lambda p: (["evaluate", "dm4", "--referential", "--referential-targets",
                                                "100000000", "--out", p / "ev"], "DEIXIS_MAX_TARGETS"),
    "train_num_envs": _train("train:\n  num_envs: 1000000\n", "train.num_envs implies 1,000,000 environments"),
    "train_num_envs_1e11": _train("train:\n  num_envs: 1.0e+11\n", "environments, over the limit"),
    "train_actor_hidden": _train("ppo:\n  actor_hidden: [100000000, 64]\n", "network parameters, over the limit"),
    "train_rollout_samples": _train("train:\n  num_envs: 4000\n  steps_per_iteration: 4000\n", "samples, over"),
    "train_seed_flag_huge": lambda p: (["train", "quick", "--out", p / "run", "--seed", "1" + "0" * 23],
                                       "--seed: must be a whole number from 0 to 4294967295"),
    "train_seed_config_huge": _train("train:\n  seed: 1.0e+23\n", "train.seed must be a whole number in [0, "),
    "generate_frames": lambda p: (["generate", *TARGET, "--apex-at", "599", "--fps", "1000", "--out", p / "g.npz"],
                                  "frames, over the limit of 100,000"),
    "convert_bvh_frame_time": _convert_file("x.bvh", lambda: bvh_text(_replace_line("Frame Time:", "Frame Time: 1e9")),
                                            "frames, over the limit", "--fps", "30"),
    "import_rate_huge": _import_markers(marker_csv_text(), "frames, over the limit", "--rate", "1e9"),
    "import_time_jump": _import_markers(marker_csv_text(times=[i / 30 for i in range(30)] +
                                                        [1e6 + i / 30 for i in range(30)]), "frames, over the limit"),
    # configs: a YAML alias chain is one short line; a key given twice is refused
    "train_alias_bomb": _train(ALIAS_BOMB, "description must be a string, got ['lol', 'lol'"),
    "train_duplicate_key": _train("sim:\n  reward:\n    w_task: 0.3\n    w_task: 0.5\n", "duplicate key 'w_task' (first on line 3)"),
    # tracebacks before: a short CSV row, an unsupported figure format, a flag of the wrong type
    "generate_short_row": _generate_csv("name,x,y,z\na,1.5,-0.5\n", "t.csv: line 2: 3 values but the header has 4"),
    "import_short_row": _import("take,target_id,x,y,z\ntake1,t1,1.5,-0.5\n", "targets.csv: line 2: 4 values but"),
    "curves_format": lambda p: (["curves", "dm4", "--out", p / "c.xyz"], "unsupported image format (extension '.xyz')"),
    "curves_no_extension": lambda p: (["curves", "dm4", "--out", p / "curves"], "(no extension)"),
    "argparse_bad_float": lambda p: (["convert", "in.npz", "out.npz", "--fps", "abc"], "invalid float value: 'abc'"),
    # data that was read wrong without a word
    "csv_milliseconds": _import_markers(marker_csv_text(times=[i * 8.333 for i in range(60)]), "name it time_ms"),
    "csv_far_cell": _import_markers(marker_csv_text().replace("0.3,", "1e300,", 1), "line 2: RFIN X is 1e+300 m"),
    "csv_duplicate_marker": _import_markers(marker_csv_text().replace("RHAND.Z", "RFIN.Z", 1),
                                            "columns 4 and 7 both hold RFIN Z"),
    "csv_one_time": _import_markers(marker_csv_text(times=[0.5] * 238), "its 238 data rows all share one time"),
    "csv_semicolons": _import_markers(marker_csv_text().replace(",", ";"), "separated by ';', not commas"),
    "target_below_floor_csv": _import("take,target_id,x,y,z\ntake1,t1,1.5,-0.5,-1\n", "1.00 m below the floor"),
    "target_below_floor_flag": lambda p: (["point", "--target", "1.5", "-0.5", "-0.5"], "below the floor"),
    "c3d_truncated": _convert_file("x.c3d", lambda: c3d_bytes()[: int(len(c3d_bytes()) * 0.8)],
                                   "truncated: its header announces 100 frames, the file holds 80"),
    "c3d_damaged_parameter": _convert_file("x.c3d", lambda: c3d_with_dimensions(128),
                                           "damaged parameter at byte 932: type 4, 128 dimensions"),
    "bvh_missing_brace": _convert_file("x.bvh", lambda: bvh_text(_drop_line("}", 3)), "not closed by '}'"),
    "bvh_duplicate_joint": _convert_file("x.bvh", lambda: bvh_text(_replace_line("JOINT", "JOINT chest", 3)),
                                         "joint 'chest' appears twice"),
    "bvh_nan_offset": _convert_file("x.bvh", lambda: bvh_text(_replace_line("OFFSET", "OFFSET nan 0 0", 2)),
                                    "x.bvh: line 12: OFFSET must be three finite numbers"),
    "bvh_frames_text": _convert_file("x.bvh", lambda: bvh_text(_replace_line("Frames:", "Frames: 1.5")),
                                     "Frames must be a whole number, got '1.5'"),
    # messages that pointed elsewhere
    "evaluate_dataset_is_a_file": lambda p: ((p / "passwd").write_text("root:x:0:0\n") and None) or
        (["evaluate", "dm4", "--dataset", p / "passwd", "--out", p / "ev"], "is a file, not a dataset folder"),
    "serve_host_not_here": lambda p: (["serve", "--host", "192.0.2.1"], "--host 192.0.2.1: not an address of this"),
    "policy_is_a_folder": lambda p: ((p / "runs").mkdir() or None) or
        (["point", *TARGET, "--policy", p / "runs"], "is a folder, not a policy file"),
    # existing outputs are never replaced without --force
    "convert_existing_npz": _convert_existing(".npz"),
    "convert_existing_bvh": _convert_existing(".bvh"),
    "convert_existing_txt": _convert_existing(".txt"),
    "render_existing_gif": _render(["--out", "@old.gif"], "old.gif exists; choose another name or pass --force",
                                  files=["old.gif"]),
    "render_existing_strip": _render(["--out", "@v.gif", "--strip", "@old.png"], "old.png exists; choose another name",
                                    files=["old.png"]),
    # unwritable or impossible outputs, refused before the work
    "convert_to_proc": _with_clip(["convert", "X", "/proc/x.npz"], "/proc/x.npz: cannot write in /proc"),
    "convert_to_proc_subfolder": _with_clip(["convert", "X", "/proc/deixis/x.npz"], "cannot create the folder"),
    "render_out_proc": _render(["--out", "/proc/v.mp4"], "--out /proc/v.mp4: cannot write in /proc"),
    "render_strip_proc": _render(["--out", "@ok.gif", "--strip", "/proc/s.png"], "--strip /proc/s.png"),
    "render_strip_format": _render(["--out", "@ok.gif", "--strip", "@s.bmp"], "use a .png, .jpg, .jpeg file name"),
    "render_out_format": _render(["--out", "@v.avi"], "use a .mp4 or .gif file name"),
    "render_duration": _render(["--out", "@v.gif", "--duration", "1e6"], "at most 60 s"),
    "render_size": _render(["--out", "@v.gif", "--size", "0", "480"], "--size must be"),
    "export_bvh_proc": _with_dataset(["data", "export", "DS", "--bvh", "/proc/bvh"], "--bvh /proc/bvh"),
    "plot_format": _with_dataset(["data", "plot", "DS", "--out", "p.xyz"], "use one of .png, .pdf, .svg"),
    "analyze_out_proc": _with_dataset(["analyze", "DS", "--out", "/proc/an"], "--out /proc/an"),
    "synth_out_proc": lambda p: (["data", "synth", "--out", "/proc/ds"], "--out /proc/ds: cannot write in /proc"),
    "evaluate_out_proc": lambda p: (["evaluate", "dm4", "--out", "/proc/ev"], "--out /proc/ev"),
    "curves_out_proc": lambda p: (["curves", "dm4", "--out", "/proc/c.png"], "--out /proc/c.png"),
    "convert_fps_huge": _with_clip(["convert", "X", "out.npz", "--fps", "1e9"], "--fps must be between 1 and 1000"),
    "convert_fps_million": _with_clip(["convert", "X", "out.npz", "--fps", "1e6"], "--fps must be between 1 and 1000"),
    "convert_fps_nan": _with_clip(["convert", "X", "out.npz", "--fps", "nan"], "--fps must be between 1 and 1000"),
    "point_duration": lambda p: (["point", *TARGET, "--duration", "1e6"], "--duration must be over 0.2 s and at most 60 s"),
    # training configs: every value's type and range, before any folder exists
    "train_negative_lr": _train("ppo:\n  learning_rate: -0.001\n", "ppo.learning_rate must be a finite number > 0"),
    "train_nan_text": _train("sim:\n  reward:\n    w_task: nan\n", "sim.reward.w_task must be a finite number >= 0, got the text 'nan'"),
    "train_quoted_number": _train('sim:\n  reward:\n    w_task: "0.3"\n', "got the text '0.3'"),
    "train_float_nan": _train("sim:\n  reward:\n    w_task: .nan\n", "sim.reward.w_task must be a finite number >= 0, got nan"),
    "train_negative_weight": _train("sim:\n  reward:\n    w_task: -5\n", "sim.reward.w_task must be a finite number >= 0, got -5"),
    "train_gamma": _train("ppo:\n  gamma: 1.5\n", "ppo.gamma must be a finite number in (0, 1]"),
    "train_probability": _train("sim:\n  episode:\n    rsi_probability: 2\n", "sim.episode.rsi_probability must be a finite number in [0, 1]"),
    "train_infinite": _train("amp:\n  gradient_penalty: .inf\n", "amp.gradient_penalty must be"),
    "train_size": _train("amp:\n  batch_size: 0\n", "amp.batch_size must be a whole number >= 1"),
    "train_fractional_int": _train("sim:\n  physics:\n    substeps: 2.5\n", "sim.physics.substeps must be a whole number >= 1"),
    "train_bad_yaml": _train("ppo: [unclosed\n", "cfg.yaml: line 2, column 1: not valid YAML"),
    "train_base_cycle": _train("base: cfg.yaml\n", "base cycle cfg -> cfg; remove one of these base: keys"),
    "train_missing_base": _train("base: gone.yaml\n", "cfg.yaml: base: experiment file"),
    "train_unknown_base": _train("base: dm64\n", "cfg.yaml: base: unknown experiment 'dm64'"),
    "train_resume_without_checkpoint": lambda p: (["train", "quick", "--out", p / "run", "--resume"],
                                                  "--resume: "),
    "train_out_proc": lambda p: (["train", "quick", "--out", "/proc/run"], "--out /proc/run"),
    # policy files torch refuses to load safely
    "policy_random_bytes": _policy_file,
    "policy_pickled_module": _pickled_module,
    # CSV files of an import
    "csv_duplicate_column": _import("take,target_id,x,y,z,z\ntake1,t1,1,0,1,1\n", "line 1: column(s) z appear more than once"),
    "csv_long_row": _import("take,target_id,x,y,z\ntake1,t1,1.5,-0.5,1.4,9\n", "line 2: 6 values but the header has 5"),
    "csv_negative_onset": _import("take,target_id,x,y,z,onset\ntake1,t1,1.5,-0.5,1.4,-1\n", "line 2: onset -1 s"),
    "csv_onset_past_end": _import("take,target_id,x,y,z,onset\ntake1,t1,1.5,-0.5,1.4,\n"
                                  "take1,t2,1.5,0.5,1.4,7\n", "line 3: onset 7 s of target 't2' is after the end"),
    "words_negative_time": _import(GOOD_TARGETS, "words.csv: line 2: word 'I' starts at -0.5 s",
                                   WORDS + "take1,I,-0.5,0.2\n"),
    "words_past_end": _import(GOOD_TARGETS, "words.csv: line 3: word 'one' (2.5-2.8 s) goes past the end",
                              WORDS + "take1,that,0.5,0.8\ntake1,one,2.5,2.8\n"),
    "words_end_before_start": _import(GOOD_TARGETS, "words.csv: line 2: word 'that' ends before it starts",
                                      WORDS + "take1,that,0.8,0.5\n"),
    "words_empty_word": _import(GOOD_TARGETS, "words.csv: line 2: word is empty", WORDS + "take1,,0.5,0.8\n"),
}
NEEDS_PROC = {name for name in PROBES if "proc" in name}


@pytest.mark.parametrize("probe", sorted(PROBES))
def test_a_bad_input_is_refused_in_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch, no_work, probe):
    if probe in NEEDS_PROC and not LINUX:
        pytest.skip("/proc is the unwritable location of this probe")
    if probe.startswith("policy_"):
        monkeypatch.undo()  # these probes are about loading the policy
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    argv, phrase = PROBES[probe](work)
    before = tree(work)
    rc, out, err = run_cli(capsys, *argv)
    line = assert_one_line_error(rc, err, phrase)
    assert "weights_only" not in line and len(line) <= 700  # a value is quoted short (a YAML alias chain)
    assert tree(work) == before  # no output, no temporary file, no run folder; existing files byte-identical
    assert not (work / "run").exists()


# ----- positive cases -----------------------------------------------------------------------------
@pytest.mark.parametrize("ext", [".npz", ".bvh", ".txt"])
def test_convert_force_replaces_an_existing_output(tmp_path, capsys, ext):
    write_npz(tiny_clip(), tmp_path / "x.npz")
    out = tmp_path / f"existing{ext}"
    out.write_bytes(b"the user's file")
    rc, stdout, _ = run_cli(capsys, "convert", tmp_path / "x.npz", out, "--force")
    assert rc == 0 and f"wrote {out}" in stdout
    assert out.read_bytes() != b"the user's file"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["x.npz", out.name])


def test_a_bom_targets_csv_imports(tmp_path, capsys):
    src = recordings(tmp_path, GOOD_TARGETS, WORDS + "take1,that,0.5,0.8\n", bom=True)
    rc, _, err = run_cli(capsys, "data", "import", src, "--out", tmp_path / "ds")
    assert rc == 0, err
    clip = Dataset.open(tmp_path / "ds").load_take("take1")
    assert [t.id for t in clip.targets] == ["t1"] and clip.targets[0].onset == 0.5
    assert [s.word for s in clip.speech] == ["that"]


def test_analyze_leaves_the_dataset_alone_unless_asked_to_write_back(tmp_path, capsys):
    root = tiny_dataset(tmp_path / "ds")
    index = root / "dataset.json"
    before = index.read_bytes()
    for flags in ([], ["--no-write-back"]):  # the default, and the old flag (now a no-op)
        rc, out, err = run_cli(capsys, "analyze", root, "--out", tmp_path / "an", "--no-figures", *flags)
        assert rc == 0, err
        assert "written to" not in out
        assert index.read_bytes() == before
    rc, out, err = run_cli(capsys, "analyze", root, "--out", tmp_path / "an", "--no-figures", "--write-back")
    assert rc == 0, err
    assert f"written to {index}" in out
    assert index.read_bytes() != before
    takes = json.loads(index.read_text())["takes"]
    assert [t["movement_source"] for t in takes if t["name"] == "take1"] == ["segmentation"]


def test_deepmimic_loop_is_optional_and_read_as_none(tmp_path, capsys):
    from deixis.motion.deepmimic import read_deepmimic, write_deepmimic

    write_deepmimic(tiny_clip(), tmp_path / "with.txt")
    doc = json.loads((tmp_path / "with.txt").read_text())
    assert doc["Loop"] == "none"  # always written
    del doc["Loop"]
    (tmp_path / "without.txt").write_text(json.dumps(doc))
    assert read_deepmimic(tmp_path / "without.txt").meta["deepmimic_loop"] == "none"
    rc, out, _ = run_cli(capsys, "info", tmp_path / "without.txt")
    assert rc == 0 and "10 at 30 fps" in out


@pytest.mark.slow
def test_render_writes_the_strip_format_its_extension_names(tmp_path, capsys):
    pytest.importorskip("mujoco")
    try:
        rc, _, err = run_cli(capsys, "render", "dm4", *TARGET, "--out", tmp_path / "v.gif", "--strip",
                             tmp_path / "s.jpg", "--size", "64", "48", "--duration", "0.3")
    except Exception as err:  # no OpenGL here
        pytest.skip(f"rendering unavailable: {err}")
    if rc != 0 and "OpenGL" in err:
        pytest.skip(err)
    assert rc == 0, err
    assert (tmp_path / "s.jpg").read_bytes()[:2] == b"\xff\xd8"  # JPEG, not PNG under a .jpg name
    assert (tmp_path / "v.gif").read_bytes()[:3] == b"GIF"
    rc, _, err = run_cli(capsys, "render", "dm4", *TARGET, "--out", tmp_path / "v.gif", "--size", "64", "48",
                         "--duration", "0.3", "--force")
    assert rc == 0, err


# ----- two commands writing the same dataset folder at once -----------------------------------------
@pytest.mark.slow
def test_two_imports_into_one_folder_at_once_the_second_refuses(tmp_path):
    """Both start while the folder is free; the lock makes the second see the first's dataset and refuse
    (the same code, ``staged_folder``, places ``data synth``'s output)."""
    src = recordings(tmp_path, GOOD_TARGETS)
    out = tmp_path / "ds"
    env = src_env()
    lock = os.open(tmp_path, os.O_RDONLY)
    fcntl.flock(lock, fcntl.LOCK_EX)  # hold the commit until both have built their copy
    try:
        procs = [subprocess.Popen([sys.executable, "-m", "deixis.cli", "data", "import", str(src), "--out", str(out)],
                                  env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for _ in range(2)]
        deadline = time.time() + 60
        while time.time() < deadline:
            staged = [p for p in tmp_path.glob(".ds.*") if (p / "dataset.json").is_file()]
            if len(staged) == 2 or any(p.poll() is not None for p in procs):
                break
            time.sleep(0.1)
    finally:
        fcntl.flock(lock, fcntl.LOCK_UN)
        os.close(lock)
    results = [p.communicate(timeout=60) + (p.returncode,) for p in procs]
    codes = sorted(rc for _, _, rc in results)
    assert codes == [0, 2], results
    loser_err = next(err for _, err, rc in results if rc == 2)
    assert_one_line_error(2, loser_err, f"{out} was written by another command while this one ran")
    assert (out / "dataset.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds", "rec"]  # no staging folder left behind


# ----- distractors: each must be an object the character could point among ---------------------------
@pytest.mark.parametrize("where, phrase", [
    (["1e300", "0", "1"], "is over 20 m away"), (["100", "0", "1"], "is over 20 m away"),
    (["0.1", "0", "1"], "is inside the character"), (["1.5", "-0.5", "1.41"], "is on the target (within 5 cm)"),
    (["1.5", "0.5", "-0.2"], "is below the floor"),
])
def test_a_distractor_that_is_no_object_is_refused(tmp_path, capsys, where, phrase):
    rc, _, err = run_cli(capsys, "point", *TARGET, "--policy", "context", "--distractor", *where)
    assert_one_line_error(rc, err, f"--distractor {' '.join(f'{float(v):g}' for v in where)} {phrase}")


# ----- a guess is said; a limit can be raised on purpose --------------------------------------------
def test_centimetres_are_read_as_centimetres_and_the_guess_is_said(tmp_path, capsys):
    src = marker_recordings(tmp_path, marker_csv_text(scale=100.0),
                            targets="take,target_id,x,y,z\ntake1,t1,150,-50,140\n")
    rc, _, err = run_cli(capsys, "data", "import", src, "--out", tmp_path / "ds")
    assert rc == 0, err
    assert err.count("deixis: warning:") == 2 and "positions read as cm" in err and "--unit" in err
    ds = Dataset.open(tmp_path / "ds")
    hand = ds.load_markers("take1").positions[0, 1]  # RHAND at (0.25, -0.2, 1.0) m
    assert np.allclose(np.abs(hand), [0.25, 0.2, 1.0])
    assert ds.take_entry("take1").kind == "markers"


def test_one_broken_cell_does_not_turn_a_take_into_millimetres(tmp_path, capsys):
    """The unit is guessed from the 99th percentile, so the 1e300 cell is refused by its line, not obeyed."""
    text = marker_csv_text(rows=200).splitlines()
    text[100] = text[100].replace("0.3,", "1e300,", 1)
    src = marker_recordings(tmp_path, "\n".join(text) + "\n")
    rc, _, err = run_cli(capsys, "data", "import", src, "--out", tmp_path / "ds")
    assert_one_line_error(rc, err, "take1.csv: line 101: RFIN X is 1e+300 m from the origin (read as m (detected))")


def test_a_limit_is_raised_on_purpose_with_its_environment_variable(tmp_path, capsys, monkeypatch):
    write_npz(tiny_clip(), tmp_path / "x.npz")  # 10 frames at 30 fps: 19 at 60
    monkeypatch.setenv("DEIXIS_MAX_FRAMES", "12")
    rc, _, err = run_cli(capsys, "convert", tmp_path / "x.npz", tmp_path / "y.npz", "--fps", "60")
    assert_one_line_error(rc, err, "implies 19 frames, over the limit of 12 (about 0.6 GB; 14 minutes at 120 Hz); ask "
                                   "for fewer, or set DEIXIS_MAX_FRAMES=19 to go beyond it on purpose")
    monkeypatch.setenv("DEIXIS_MAX_FRAMES", "19")
    rc, _, err = run_cli(capsys, "convert", tmp_path / "x.npz", tmp_path / "y.npz", "--fps", "60")
    assert rc == 0, err
    monkeypatch.setenv("DEIXIS_MAX_FRAMES", "many")
    rc, _, err = run_cli(capsys, "convert", tmp_path / "x.npz", tmp_path / "z.npz", "--fps", "60")
    assert_one_line_error(rc, err, "DEIXIS_MAX_FRAMES='many' must be a whole number")


def test_render_is_not_limited_to_the_models_offscreen_buffer(tmp_path, capsys):
    pytest.importorskip("mujoco")
    rc, _, err = run_cli(capsys, "render", "dm4", *TARGET, "--out", tmp_path / "v.gif", "--size", "1288", "728",
                         "--duration", "0.25")
    if rc != 0 and "OpenGL" in err or "offscreen rendering is unavailable" in err:
        pytest.skip(err)
    assert rc == 0, err
    from PIL import Image

    assert Image.open(tmp_path / "v.gif").size == (1288, 728)


# ----- two writers at once, and Ctrl-C as a person presses it ---------------------------------------
def _deixis(*args, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "deixis.cli", *[str(a) for a in args]], env=src_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def _wait_for(condition, procs, seconds: float = 120) -> bool:
    """Poll ``condition()`` until it holds (True) or a process ends or time runs out (False)."""
    deadline = time.time() + seconds
    while time.time() < deadline:
        if condition():
            return True
        if any(p.poll() is not None for p in procs):
            return False
        time.sleep(0.005)
    return False


def _written(folder: Path, pattern: str) -> bool:
    """Whether a file matching ``pattern`` in ``folder`` has bytes in it. A temporary file can be renamed between
    the listing and its stat (the writer is running), so one that is gone counts as not written."""
    for path in folder.glob(pattern):
        try:
            if path.stat().st_size:
                return True
        except FileNotFoundError:
            continue
    return False


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_two_generates_into_one_file_at_once_the_second_refuses(tmp_path):
    """Both pass the start-up check (the file does not exist yet); the folder's lock, held here until both are
    writing, makes them commit one after the other, and the second finds the first's file and refuses."""
    out = tmp_path / "cc.bvh"
    lock = os.open(tmp_path, os.O_RDONLY)
    fcntl.flock(lock, fcntl.LOCK_EX)
    try:
        procs = [_deixis("generate", *TARGET, "--duration", "0.5", "--policy", policy, "--out", out)
                 for policy in ("dm4", "dm32")]
        both = _wait_for(lambda: len([p for p in tmp_path.glob(".cc.*.bvh") if not p.name.startswith("..")]) == 2,
                         procs)
    finally:
        fcntl.flock(lock, fcntl.LOCK_UN)
        os.close(lock)
    results = [p.communicate(timeout=120) + (p.returncode,) for p in procs]
    assert both, results
    assert sorted(rc for _, _, rc in results) == [0, 2], results
    loser = next(err for _, err, rc in results if rc == 2)
    assert_one_line_error(2, loser, f"{out} was written by another command while this one ran")
    winner = next(stdout for stdout, _, rc in results if rc == 0)
    policy = "dm4" if "dm4" in winner else "dm32"
    assert out.read_text().startswith("HIERARCHY") and policy in winner
    assert [p.name for p in tmp_path.iterdir()] == ["cc.bvh"]  # no temporary file of the loser


def _interrupt_when(proc: subprocess.Popen, condition) -> bool:
    """Send SIGINT to the command's process group, as Ctrl-C in a terminal does, once ``condition()`` holds."""
    hit = _wait_for(condition, [proc])
    if hit:
        os.killpg(proc.pid, signal.SIGINT)
    return hit


@on_linux
def test_ctrl_c_while_a_sweep_writes_leaves_the_earlier_sweep_whole(tmp_path, capsys):
    grid = ["--azimuth-step", "120", "--heights", "1.3", "--distances", "2", "--out", tmp_path / "sw"]
    rc, _, err = run_cli(capsys, "sweep", "dm4", *grid)
    assert rc == 0, err
    before = tree(tmp_path / "sw")
    proc = _deixis("sweep", "amp-fr", *grid, start_new_session=True)
    # sweep.json's temporary is written before the figure is drawn: Ctrl-C then falls between the two files.
    hit = _interrupt_when(proc, lambda: _written(tmp_path / "sw", ".sweep.*.json"))
    _, err = proc.communicate(timeout=120)
    assert hit, err
    assert proc.returncode == 130 and err == "deixis: interrupted\n", err
    assert tree(tmp_path / "sw") == before  # the dm4 pair, byte for byte; no temporary left


@on_linux
def test_ctrl_c_while_generate_replaces_a_folder_keeps_every_earlier_file(tmp_path, capsys):
    csv = tmp_path / "t.csv"
    csv.write_text("name,x,y,z\n" + "".join(f"m{i},{1.5 + 0.1 * i},-0.5,1.3\n" for i in range(8)))
    out = tmp_path / "g"
    rc, _, err = run_cli(capsys, "generate", "--targets", csv, "--out", out, "--policy", "dm4", "--duration", "0.5",
                         "--format", "bvh")
    assert rc == 0, err
    before = tree(out)
    proc = _deixis("generate", "--targets", csv, "--out", out, "--policy", "dm32", "--duration", "0.5", "--format",
                   "bvh", "--force", start_new_session=True)
    hit = _interrupt_when(proc, lambda: _written(out, "..m*.bvh") or _written(out, ".m*.bvh"))
    _, err = proc.communicate(timeout=120)
    assert hit, err
    if proc.returncode == 0:  # Ctrl-C came during the moves, which it waits for: the whole new set is there
        assert set(tree(out)) == set(before) and all(tree(out)[k] != before[k] for k in before)
    else:
        assert proc.returncode == 130 and err == "deixis: interrupted\n", err
        assert tree(out) == before
    assert _temporaries(out) == []


def test_ctrl_c_that_an_extension_import_turns_into_an_import_error_is_still_one_line(capsys, monkeypatch):
    """A real SIGINT while a C extension imports (as numpy does at start-up, where the KeyboardInterrupt comes
    back as "PyCapsule_Import could not import module ..."): the user still reads one line, exit 130."""
    def build_parser():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)  # the handler runs here
        except KeyboardInterrupt:
            raise ImportError('PyCapsule_Import could not import module "datetime"') from None
        raise AssertionError("no SIGINT arrived")

    previous = signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(cli, "build_parser", build_parser)
    try:
        assert cli.main(["sweep", "dm4"]) == 130
    finally:
        signal.signal(signal.SIGINT, previous)
    assert capsys.readouterr().err == "deixis: interrupted\n"
    # an ImportError of its own, with no Ctrl-C, is not hidden as an interrupt
    monkeypatch.setattr(cli, "build_parser", lambda: (_ for _ in ()).throw(ImportError("no module named x")))
    try:
        with pytest.raises(ImportError, match="no module named x"):
            cli.main(["sweep", "dm4"])
    finally:
        signal.signal(signal.SIGINT, previous)


@on_linux
def test_ctrl_c_during_start_up_is_one_line(tmp_path):
    """SIGINT once the command modules are being imported (numpy is mapped), before any work."""
    proc = _deixis("sweep", "dm4", "--out", tmp_path / "sw", start_new_session=True)

    def importing() -> bool:
        try:
            return "numpy" in Path(f"/proc/{proc.pid}/maps").read_text()
        except OSError:
            return False

    hit = _interrupt_when(proc, importing)
    _, err = proc.communicate(timeout=120)
    assert hit, err
    assert proc.returncode == 130 and err == "deixis: interrupted\n", err
    assert not (tmp_path / "sw").exists()
