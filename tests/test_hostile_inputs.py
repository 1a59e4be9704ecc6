"""A hostile tester's probes, each through the real CLI: every bad input is refused with a non-zero exit and
exactly ONE line on stderr (``deixis: error: ...``, no traceback), and leaves nothing behind -- no output, no
temporary file, no partial run folder, an existing file byte-identical. Beside them, the positive cases of the
fixes: ``--force`` replaces, a BOM CSV imports, ``analyze --write-back`` writes and the default does not."""

from __future__ import annotations

import fcntl
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from analysis_fixtures import pointing_take
from deixis import cli
from deixis.body import N_JOINTS
from deixis.dataset import Dataset
from deixis.motion import MotionClip
from deixis.motion.clip import Movement, Target
from deixis.motion.npz import write_npz

LINUX = sys.platform.startswith("linux")
on_linux = pytest.mark.skipif(not LINUX, reason="/proc is the unwritable location of these probes")
TARGET = ["--target", "1.5", "-0.5", "1.4"]


# ----- helpers ------------------------------------------------------------------------------------
def tiny_clip(n: int = 10) -> MotionClip:
    """A still clip: n frames at 30 fps ((n - 1) / 30 s)."""
    return MotionClip(30.0, np.tile([0, 0, 0.89], (n, 1)), np.tile([1.0, 0, 0, 0], (n, 1)), np.zeros((n, N_JOINTS)))


def run_cli(capsys, *args) -> tuple[int, str, str]:
    rc = cli.main([str(a) for a in args])
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def assert_one_line_error(rc: int, err: str, phrase: str | None = None) -> str:
    assert rc != 0
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and not any(re.match(r"\s+File", line) for line in lines), err
    assert lines[0].startswith("deixis: error: "), err
    if phrase:
        assert phrase in lines[0], lines[0]
    return lines[0]


def tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None for folders): what a refusal must leave as it was."""
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


@pytest.fixture
def no_work(monkeypatch):
    """Make loading a policy or rendering fail loudly: a refusal must come before either."""
    def forbidden(*args, **kwargs):
        raise AssertionError("the command started the expensive work before refusing")

    import deixis.render
    import deixis.rl.policy

    monkeypatch.setattr(deixis.rl.policy, "load_policy", forbidden)
    monkeypatch.setattr(deixis.render, "MotionRenderer", forbidden)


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


PROBES = {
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
    "train_nan_text": _train("sim:\n  w_task: nan\n", "sim.w_task must be a finite number >= 0, got the text 'nan'"),
    "train_quoted_number": _train('sim:\n  w_task: "0.3"\n', "got the text '0.3'"),
    "train_float_nan": _train("sim:\n  w_task: .nan\n", "sim.w_task must be a finite number >= 0, got nan"),
    "train_negative_weight": _train("sim:\n  w_task: -5\n", "sim.w_task must be a finite number >= 0, got -5"),
    "train_gamma": _train("ppo:\n  gamma: 1.5\n", "ppo.gamma must be a finite number in (0, 1]"),
    "train_probability": _train("sim:\n  rsi_probability: 2\n", "sim.rsi_probability must be a finite number in [0, 1]"),
    "train_infinite": _train("amp:\n  gradient_penalty: .inf\n", "amp.gradient_penalty must be"),
    "train_size": _train("amp:\n  batch_size: 0\n", "amp.batch_size must be a whole number >= 1"),
    "train_fractional_int": _train("sim:\n  substeps: 2.5\n", "sim.substeps must be a whole number >= 1"),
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
    assert "weights_only" not in line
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
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(cli.__file__).parents[1]),
                                                        os.environ.get("PYTHONPATH", "")])}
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
