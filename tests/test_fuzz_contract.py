"""Property-based probes of the error contract (Hypothesis): flags, config values and mutated CSV, BVH and C3D
files, drawn at random, each run as a real ``deixis`` command in its own process under a memory limit
(``tests/probe_server.py`` forks one per probe and sets ``RLIMIT_AS``).

Whatever is drawn, a command either succeeds and leaves its whole output and no temporary file, or it is
refused: a non-zero exit, exactly one ``deixis: error:`` line on stderr (after at most a few ``deixis:
warning:`` lines, each stating a guess), no traceback, nothing written and every earlier file byte-identical.
No probe may run past its time or its memory. The flag and config draws always include at least one bad
value, so none of them starts the real work. CI runs the fixed-seed ``ci`` profile (registered in conftest);
``pytest tests/test_fuzz_contract.py --hypothesis-profile=deep`` draws many more."""

from __future__ import annotations

import re
import sys
import tempfile
from pathlib import Path

import pytest

pytest.importorskip("hypothesis")  # the dev extra
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from contract import ProbeServer, tiny_clip, tree
from deixis.limits import LIMITS
from deixis.motion.npz import write_npz
from test_hostile_inputs import TARGET, bvh_text, c3d_bytes, marker_csv_text, marker_recordings

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the probe server forks and reads /proc")

#: What a probe may map beyond what the server had mapped when it forked (RLIMIT_AS), and the peak resident
#: memory it may reach (the server's own ~0.3 GB of numpy, torch and MuJoCo included).
MEMORY_BYTES = 1_500_000_000
MAX_RSS_KB = 1_200_000
TIMEOUT_S = 60


@pytest.fixture(scope="module")
def server():
    s = ProbeServer()
    yield s
    s.close()


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def fresh(workspace: Path) -> Path:
    return Path(tempfile.mkdtemp(dir=workspace))


def check_contract(server: ProbeServer, argv: list, work: Path, may_succeed: bool = False) -> dict:
    """Run ``argv`` in ``work`` and assert the contract; returns the probe's answer."""
    before = tree(work)
    r = server.run(argv, work, MEMORY_BYTES, TIMEOUT_S)
    what = f"deixis {' '.join(map(str, argv))}\n{r['stderr'][-2000:]}"
    assert not r["timed_out"], what
    assert r["rc"] >= 0, f"killed by signal {-r['rc']}: {what}"
    assert r["maxrss_kb"] <= MAX_RSS_KB, f"{r['maxrss_kb']} kB: {what}"
    assert "Traceback" not in r["stderr"], what
    after = tree(work)
    left = [name for name in after if Path(name).name.startswith(".") and name not in before]
    assert not left, f"temporaries left: {left}: {what}"
    if r["rc"] == 0:
        assert may_succeed, f"accepted: {what}"
        assert all(after.get(k) == v for k, v in before.items()), f"an earlier file changed: {what}"
        return r
    lines = [ln for ln in r["stderr"].splitlines() if not ln.startswith("deixis: warning: ")]
    assert len(lines) == 1 and lines[0].startswith("deixis: error: "), what
    assert len(lines[0]) <= 700, what
    assert not re.search(r"\b(Error|Exception)\b:|errno|invalid literal|object has no attribute", lines[0]), what
    assert after == before, f"a refusal changed the folder: {what}"
    return r


# ----- flags --------------------------------------------------------------------------------------
def numbers(low: float, high: float) -> st.SearchStrategy[str]:
    """Text of a number outside [low, high], or no number at all."""
    outside = st.one_of(st.floats(max_value=low, exclude_max=True, allow_nan=False),
                        st.floats(min_value=high, exclude_min=True, allow_nan=False))
    return st.one_of(outside.map(repr), st.sampled_from(["nan", "inf", "-inf", "abc", "", "1e999", "0x10", "1;5",
                                                         "½", "--", "1e309"]))


def texts() -> st.SearchStrategy[str]:
    return st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=40)


def _sweep_grid(draw) -> list[str]:
    """A grid past the target limit: a tiny azimuth step, or thousands of heights or distances."""
    kind = draw(st.sampled_from(["step", "heights", "distances"]))
    if kind == "step":
        return ["--azimuth-step", repr(draw(st.floats(min_value=1e-9, max_value=0.07)))]
    n = draw(st.integers(min_value=2000, max_value=20000))
    return [f"--{kind}", ",".join(["1.3" if kind == "heights" else "2"] * n)]


def _generate_frames(draw) -> list[str]:
    """An --apex-at and --fps each in range whose frames together pass the limit."""
    fps = draw(st.floats(LIMITS["frames"].default / 590, 1000))
    return ["--apex-at", repr(draw(st.floats(LIMITS["frames"].default / fps + 1e-6, 600))), "--fps", repr(fps)]


BAD_FLAGS = {
    "sweep": [
        lambda d: ["--azimuth-step", d(numbers(1e-9, 360))],
        lambda d: ["--heights", d(st.one_of(numbers(0, 5), texts().filter(lambda t: not re.fullmatch(r"[\d.,\s]+", t))))],
        lambda d: ["--distances", d(numbers(0.3, 20))],
        _sweep_grid,
    ],
    "generate": [
        lambda d: ["--fps", d(numbers(1, 1000))],
        lambda d: ["--apex-at", d(numbers(1e-9, 600))],
        lambda d: ["--duration", d(numbers(0.2 + 1e-9, 60))],
        _generate_frames,
        lambda d: ["--out", d(st.sampled_from(["x.xyz", "noext", "/proc/x.npz", "."]))],
    ],
    "point": [
        lambda d: ["--duration", d(numbers(0.2 + 1e-9, 60))],
        lambda d: ["--target", d(numbers(-20, 20)), "0", "1"],
        lambda d: ["--target", "1.5", "0", repr(d(st.floats(max_value=-1e-3, allow_nan=False)))],  # below the floor
        lambda d: ["--policy", d(st.sampled_from(["nope", "/etc", "/dev/null", "x.pt"]))],
    ],
    "render": [
        lambda d: ["--size", str(d(st.integers(-10**9, 15) | st.integers(4097, 10**9))), "64"],
        lambda d: ["--size", "4096", "4096", "--duration", "60"],  # pixels
        lambda d: ["--duration", d(numbers(0.2 + 1e-9, 60))],
        lambda d: ["--out", d(st.sampled_from(["v.avi", "v", "/proc/v.mp4"]))],
        lambda d: ["--strip", d(st.sampled_from(["s.bmp", "s", "/proc/s.png"]))],
    ],
    "evaluate": [
        lambda d: ["--referential", "--referential-targets", str(d(st.integers(5001, 10**30) | st.integers(-10**9, 0)))],
        lambda d: ["--dataset", d(st.sampled_from(["/etc/passwd", "/nonexistent", "/proc"]))],
        lambda d: ["--horizon", d(texts())],
    ],
    "convert": [
        lambda d: ["--fps", d(numbers(1, 1000))],
        lambda d: ["--unit", d(st.sampled_from(["parsec", "-1", "0", "nan"]))],
    ],
    "data synth": [
        lambda d: ["--seed", d(st.one_of(st.integers(2**32, 10**40).map(str), st.integers(max_value=-1).map(str),
                                        st.sampled_from(["1e23", "abc", "1.5"])))],
        lambda d: ["--out", d(st.sampled_from(["/proc/ds", "/dev/null"]))],
    ],
}


def base_argv(command: str) -> list[str]:
    """A valid command line, each bad flag drawn is added to (argparse: the last of a flag given twice wins)."""
    return {
        "sweep": ["sweep", "dm4", "--out", "sw"],
        "generate": ["generate", *TARGET, "--out", "g.npz", "--policy", "dm4"],
        "point": ["point", *TARGET, "--policy", "dm4"],
        "render": ["render", "dm4", *TARGET, "--out", "v.gif", "--size", "64", "48"],
        "evaluate": ["evaluate", "dm4", "--out", "ev"],
        "convert": ["convert", "x.npz", "y.npz"],
        "data synth": ["data", "synth", "--out", "ds"],
    }[command]


@st.composite
def bad_flags(draw):
    command = draw(st.sampled_from(sorted(BAD_FLAGS)))
    makers = draw(st.lists(st.sampled_from(BAD_FLAGS[command]), min_size=1, max_size=3))
    flags = [a for make in makers for a in make(draw)]
    return command, flags


@pytest.mark.slow  # 5 s: many CLI runs
@given(bad_flags())
def test_bad_flags_are_refused_in_one_line(server, workspace, probe):
    command, flags = probe
    work = fresh(workspace)
    write_npz(tiny_clip(), work / "x.npz")
    (work / "earlier.txt").write_text("an earlier output")
    check_contract(server, base_argv(command) + flags, work)


# ----- config values ------------------------------------------------------------------------------
def _range_tables():
    from deixis.experiments import TrainConfig
    from deixis.rl.amp import AMPConfig
    from deixis.rl.ppo import PPOConfig
    from deixis.sim.config import SimConfig

    # the sim section's keys are "physics.timestep" and so on: nested one level deeper in the YAML
    return {"train": TrainConfig.RANGES, "ppo": PPOConfig.RANGES, "amp": AMPConfig.RANGES, "sim": SimConfig.RANGES}


def _sim_names() -> set[str]:
    from deixis.sim.config import SECTION_OF, SECTIONS

    return {*SECTION_OF, *SECTIONS}  # flat field names are still read (the old form), sections are mappings


SIM_NAMES = _sim_names()


def outside(spec) -> st.SearchStrategy:
    """A YAML value that ``spec`` (a ``deixis.ranges.Range``) refuses."""
    options = [st.sampled_from([".nan", ".inf", "-.inf", "'1'", "true", "[1, 2]", "{a: 1}", "abc", "0x"])]
    if spec.low is not None:
        below = st.floats(max_value=spec.low, exclude_max=not spec.low_open, allow_nan=False, allow_infinity=False)
        options.append(below.filter(lambda v: v < spec.low or spec.low_open).map(repr))
    if spec.high is not None:
        above = st.floats(min_value=spec.high, exclude_min=not spec.high_open, allow_nan=False, allow_infinity=False)
        options.append(above.map(repr))
    if spec.integer:
        options.append(st.floats(1.01, 1e6).filter(lambda v: not v.is_integer()).map(repr))
    if not spec.optional:
        options.append(st.just("null"))
    return st.one_of(options)


SIZES = {  # values past the limits of deixis.limits
    "train.num_envs": st.integers(4097, 10**15).map(str),
    "ppo.actor_hidden": st.integers(10**5, 10**12).map(lambda n: f"[{n}, {n}]"),
    "amp.hidden": st.lists(st.integers(10**4, 10**6), min_size=2, max_size=4).map(str),
    "amp.replay_size": st.integers(10**6 + 1, 10**18).map(str),
    "ppo.minibatch_size": st.integers(10**6 + 1, 10**18).map(str),
}


@st.composite
def bad_config(draw):
    tables = _range_tables()
    section = draw(st.sampled_from(sorted(tables)))
    kind = draw(st.sampled_from(["range", "size", "unknown", "duplicate", "alias", "yaml"]))
    entries: list[tuple[str, str, str]] = []
    if kind == "range":
        key = draw(st.sampled_from(sorted(tables[section])))
        entries.append((section, key, draw(outside(tables[section][key]))))
    elif kind == "size":
        name = draw(st.sampled_from(sorted(SIZES)))
        entries.append((*name.split("."), draw(SIZES[name])))
    elif kind == "unknown":
        entries.append((section, draw(st.from_regex(r"[a-z_]{1,20}", fullmatch=True).filter(
            lambda k: k not in tables[section] and k not in ("hidden", "actor_hidden", "critic_hidden", "mode")
            and k not in SIM_NAMES)), "1"))
    if kind == "alias":
        text = ("description: &a [" + ",".join(['"x"'] * 9) + "]\nsim:\n" + "".join(
            f"  w_{c}: &{c} [" + ",".join([f"*{p}"] * 9) + "]\n" for p, c in zip("abcdefgh", "bcdefghi")))
        return text
    if kind == "yaml":
        return draw(st.sampled_from(["ppo: [unclosed\n", "sim: {a: 1\n", "\t- x\n", "a: b: c\n", "{{{\n", "*x\n"]))
    # Other keys with values drawn at random beside the bad one (valid or not).
    for _ in range(draw(st.integers(0, 3))):
        s = draw(st.sampled_from(sorted(tables)))
        k = draw(st.sampled_from(sorted(tables[s])))
        entries.append((s, k, draw(st.sampled_from(["1", "0.5", "0", "-1", "1.0e+30", ".nan", "x"]))))
    if kind == "duplicate":
        key = draw(st.sampled_from(sorted(tables[section])))
        entries += [(section, key, "1"), (section, key, "2")]
    text = ""
    by_section: dict[str, list[str]] = {}
    for s, k, v in entries:
        sub, _, k = k.rpartition(".")  # a sim key: its sub-section, one level deeper
        by_section.setdefault(s, []).append((sub, f"  {'  ' if sub else ''}{k}: {v}\n"))
    for s, lines in by_section.items():
        text += f"{s}:\n"
        for sub in dict.fromkeys(sub for sub, _ in lines):  # each sub-section once, in order
            text += (f"  {sub}:\n" if sub else "") + "".join(line for name, line in lines if name == sub)
    return text


@given(bad_config())
def test_bad_config_values_are_refused_in_one_line(server, workspace, text):
    work = fresh(workspace)
    (work / "cfg.yaml").write_text(text)
    r = check_contract(server, ["train", "cfg.yaml", "--out", "run", "--no-progress"], work)
    assert "cfg.yaml" in r["stderr"], r["stderr"]  # names the file


# ----- file mutations -----------------------------------------------------------------------------
HOSTILE_CELLS = ["", "nan", "NaN", "1e300", "-1e300", "inf", "abc", "1,5", "١٢", "0x1", "1e-320", "  ", "\"", "9" * 400]


@st.composite
def mutated_csv(draw) -> str:
    rows = [r.split(",") for r in marker_csv_text(rows=draw(st.integers(2, 80))).splitlines()]
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["cell", "drop_cell", "add_cell", "dup_column", "separator", "time_ms",
                                   "time_jump", "time_back", "time_same", "drop_row", "truncate", "header", "scale"]))
        i = draw(st.integers(1, len(rows) - 1)) if len(rows) > 1 else 0
        if op == "cell":
            rows[i][draw(st.integers(0, len(rows[i]) - 1))] = draw(st.sampled_from(HOSTILE_CELLS))
        elif op == "drop_cell" and rows[i]:
            rows[i].pop(draw(st.integers(0, len(rows[i]) - 1)))
        elif op == "add_cell":
            rows[i].append(draw(st.sampled_from(HOSTILE_CELLS)))
        elif op == "dup_column":
            rows[0][draw(st.integers(1, len(rows[0]) - 1))] = draw(st.sampled_from(rows[0][1:]))
        elif op == "separator":
            return "\n".join(";".join(r) for r in rows) + "\n"
        elif op in ("time_ms", "time_jump", "time_back", "time_same"):
            for k, r in enumerate(rows[1:], start=1):
                t = float(r[0]) if re.fullmatch(r"[\d.e+-]+", r[0] or "x") else 0.0
                r[0] = repr({"time_ms": t * 1000, "time_jump": t + (1e6 if k >= i else 0), "time_back": -t,
                             "time_same": 0.5}[op])
        elif op == "drop_row" and len(rows) > 1:
            rows.pop(i)
        elif op == "truncate":
            text = "\n".join(",".join(r) for r in rows)
            return text[: draw(st.integers(0, len(text)))]
        elif op == "header":
            rows[0][draw(st.integers(0, len(rows[0]) - 1))] = draw(texts())
        elif op == "scale":
            factor = draw(st.sampled_from([10.0, 100.0, 1000.0, 1e6, 1e-6]))
            for r in rows[1:]:
                r[1:] = [repr(float(v) * factor) if re.fullmatch(r"-?[\d.]+(e-?\d+)?", v) else v for v in r[1:]]
    return "\n".join(",".join(r) for r in rows) + "\n"


@given(mutated_csv(), st.sampled_from([[], ["--rate", "120"], ["--rate", "1e9"], ["--unit", "mm"]]))
def test_mutated_marker_csvs_are_imported_whole_or_refused(server, workspace, text, flags):
    work = fresh(workspace)
    src = marker_recordings(work, text)
    (work / "ds").mkdir()
    (work / "ds" / "earlier.txt").write_text("not a dataset: never replaced")
    r = check_contract(server, ["data", "import", src, "--out", work / "out", *flags], work, may_succeed=True)
    if r["rc"] == 0:
        assert (work / "out" / "dataset.json").is_file()


@st.composite
def mutated_bvh(draw) -> str:
    lines = bvh_text().splitlines()
    motion = lines.index("MOTION")
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["drop", "duplicate", "number", "brace", "frame_time", "frames", "joint",
                                   "truncate", "channels"]))
        i = draw(st.integers(0, len(lines) - 1))
        if op == "drop":
            lines.pop(i)
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "number":
            tokens = lines[i].split()
            numeric = [k for k, t in enumerate(tokens) if re.fullmatch(r"-?[\d.]+(e-?\d+)?", t)]
            if numeric:
                tokens[draw(st.sampled_from(numeric))] = draw(st.sampled_from(HOSTILE_CELLS[1:]))
                lines[i] = " ".join(tokens)
        elif op == "brace":
            braces = [k for k, ln in enumerate(lines[:motion]) if ln.strip() in "{}" and ln.strip()]
            if braces:
                lines.pop(draw(st.sampled_from(braces)))
        elif op in ("frame_time", "frames", "joint", "channels"):
            prefix = {"frame_time": "Frame Time", "frames": "Frames", "joint": "JOINT", "channels": "CHANNELS"}[op]
            found = [k for k, ln in enumerate(lines) if ln.strip().startswith(prefix)]
            if not found:  # an earlier mutation removed it
                continue
            k = draw(st.sampled_from(found))
            lines[k] = {
                "frame_time": lambda: "Frame Time: " + draw(st.sampled_from(["1e9", "0", "-1", "nan", "1e-12", "abc"])),
                "frames": lambda: "Frames: " + draw(st.sampled_from(["1e9", "0", "-3", "1.5", "abc", str(10**20)])),
                "joint": lambda: "JOINT chest",
                "channels": lambda: re.sub(r"CHANNELS \d+", "CHANNELS " + draw(st.sampled_from(["5", "x", "1e9", "-6"])),
                                           lines[k]),
            }[op]()
        elif op == "truncate":
            text = "\n".join(lines)
            return text[: draw(st.integers(0, len(text)))]
        motion = lines.index("MOTION") if "MOTION" in lines else len(lines)
    return "\n".join(lines) + "\n"


@given(mutated_bvh(), st.sampled_from([[], ["--fps", "30"], ["--fps", "1000"]]))
def test_mutated_bvh_files_are_converted_whole_or_refused(server, workspace, text, flags):
    work = fresh(workspace)
    (work / "x.bvh").write_text(text)
    (work / "earlier.npz").write_bytes(b"an earlier output")
    check_contract(server, ["convert", "x.bvh", "out.npz", *flags], work, may_succeed=True)


_C3D = c3d_bytes(40)


@st.composite
def mutated_c3d(draw) -> bytes:
    data = bytearray(_C3D)
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["truncate", "byte", "header_word"]))
        if op == "truncate":
            data = data[: draw(st.integers(0, len(data)))]
        elif op == "byte" and data:
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
        elif op == "header_word" and len(data) >= 24:
            k = draw(st.sampled_from([2, 4, 6, 8, 10]))  # points, analogs, first and last frame, gap
            data[k:k + 2] = draw(st.integers(0, 65535)).to_bytes(2, "little")
    return bytes(data)


@given(mutated_c3d())
def test_mutated_c3d_files_are_converted_whole_or_refused(server, workspace, data):
    work = fresh(workspace)
    (work / "x.c3d").write_bytes(data)
    check_contract(server, ["convert", "x.c3d", "out.npz"], work, may_succeed=True)
