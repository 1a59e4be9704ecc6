"""Mutation testing of the modules the published numbers rest on: mutmut changes one thing at a time in a
module (an operator, a number, a default, a call) and runs the fast tests that cover that module; a mutant the
tests still pass is a change to the formulas that nothing would catch.

    .venv/bin/python benchmarks/mutation.py [--modules pointing observer ...] [--work DIR] [--children 1]
    .venv/bin/python benchmarks/mutation.py --work DIR --retest        # re-test the survivors with today's tests
    .venv/bin/python benchmarks/mutation.py --work DIR --report-only   # rewrite the report from finished runs

Needs the ``mutation`` extra (mutmut 3). Each module runs in its own copy of the repository (under ``--work``,
a temporary folder unless given; give one to resume an interrupted run or to ``mutmut browse`` it afterwards),
under ``nice -n 15``, with only the fast tests ``MODULES`` maps it to, so a mutant costs seconds, not the whole
suite's minutes. mutmut 3 mutates code inside functions (defaults included), not module-level constants: those
are pinned by ``tests/test_pinned_formulas.py``. Writes ``benchmarks/results/mutation.json`` (every surviving
mutant with its file, line and change; the equivalent ones with the reason) and ``mutation.md`` (the table);
a run of some modules keeps the others' earlier results. Not run in CI: on 2 shared cores the small modules take
minutes each, the big ones hours (``--sample N`` tests a seeded sample of N).
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from deixis.fileio import write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
#: Module -> the fast tests that cover it (mutmut runs, for each mutant, those of them that reach the function).
#: Tests that generate the synthetic dataset (the ``synthetic_dataset`` fixture, a minute per mutant) or train (PPO on
#: Pendulum, AMP's toy problem) are left out: the README-table checks on the shipped copy and one update step
#: checked against the formulas cover the same code in seconds.
PINNED = "tests/test_pinned_formulas.py"
TABLES = "tests/test_readme_tables.py::"
TABLES_I_II = TABLES + "test_tables_i_ii_are_what_deixis_analyze_prints"
TABLES_III_IV = TABLES + "test_tables_iii_iv_are_what_deixis_evaluate_prints"
RL_UPDATES = "tests/test_rl_update_formulas.py"  # one update against the formulas; the training tests take minutes
MODULES = {
    "pointing": ("src/deixis/pointing.py", [PINNED, "tests/test_sim_rewards.py", "tests/test_observer.py"]),
    "observer": ("src/deixis/observer.py", [PINNED, "tests/test_observer.py", "tests/test_sim_rewards.py"]),
    "transforms": ("src/deixis/transforms.py", [PINNED, "tests/test_transforms.py", "tests/test_sim_rewards.py"]),
    "sim/rewards": ("src/deixis/sim/rewards.py", [PINNED, "tests/test_sim_rewards.py", "tests/test_sim_precision.py"]),
    "analysis/segment": ("src/deixis/analysis/segment.py", [PINNED, "tests/test_analysis_segment_frames.py",
                                                            "tests/test_analysis_segment_walks.py",
                                                            "tests/test_analysis_segment.py", TABLES_I_II]),
    "analysis/metrics": ("src/deixis/analysis/metrics.py", [PINNED, "tests/test_analysis_metrics.py",
                                                            "tests/test_analysis_report.py", TABLES_I_II]),
    "rl/ppo": ("src/deixis/rl/ppo.py", [PINNED, RL_UPDATES, "tests/test_rl_ppo.py::test_actor_starts_at_action_zero",
                                        "tests/test_rl_ppo.py::test_gae_bootstraps_truncation_but_not_termination"]),
    "rl/amp": ("src/deixis/rl/amp.py", [PINNED, RL_UPDATES, "tests/test_rl_amp.py::test_style_reward_formula",
                                        "tests/test_rl_amp.py::test_replay_buffer_keeps_the_latest_samples"]),
    "evaluation/protocol": ("src/deixis/evaluation/protocol.py", [PINNED, "tests/test_evaluation_protocol.py",
                                                                  TABLES_III_IV]),
    "evaluation/metrics": ("src/deixis/evaluation/metrics.py", [
        PINNED, "tests/test_evaluation.py::test_curve_metrics_match_hand_computed_derivatives",
        "tests/test_evaluation.py::test_summarize_uses_sample_sd", TABLES_III_IV]),
}
#: What the copies need besides src/ and tests/ (tests read the README, scripts and docs).
COPY = ("src/", "tests/", "benchmarks/", "tools/", "docs/", "README.md", "pyproject.toml", "LICENSE")
#: Mutants that change no behaviour, each with its reason: name -> {"mutated_line", "reason"}. The line guards the
#: name: when the code changes and mutmut renumbers, a stale entry no longer matches and its mutant is reported
#: as a survivor again.
EQUIVALENT = json.loads((ROOT / "benchmarks" / "mutation_equivalent.json").read_text())
#: Survivors that do change behaviour, each with why no fast test sees it (they still count as surviving).
KNOWN = json.loads((ROOT / "benchmarks" / "mutation_survivors.json").read_text())
BAD = ("survived", "no tests", "suspicious", "segfault")  # statuses that count against a module


def work_copy(work: Path, module: str, tests: list[str]) -> Path:
    """A copy of the repository whose pyproject tells mutmut to mutate ``module`` and run ``tests``."""
    if (work / "pyproject.toml").is_file():
        return work  # resume an earlier run
    work.mkdir(parents=True, exist_ok=True)
    for name in COPY:
        src, dest = ROOT / name, work / name.rstrip("/")
        if src.is_dir():
            shutil.copytree(src, dest, ignore=shutil.ignore_patterns("__pycache__", "results"))
        elif src.is_file():
            shutil.copy2(src, dest)
    config = {"source_paths": ["src"], "only_mutate": [module], "pytest_add_cli_args_test_selection": tests,
              "pytest_add_cli_args": ["-q", "-p", "no:cacheprovider", "-x"],
              "also_copy": [n.rstrip("/") for n in COPY if n not in ("src/", "tests/", "pyproject.toml")]}
    toml = "\n[tool.mutmut]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in config.items())
    with open(work / "pyproject.toml", "a") as f:
        f.write(toml)
    return work


def module_name(path: str) -> str:
    """``src/deixis/sim/rewards.py`` -> ``deixis.sim.rewards`` (the prefix of mutmut's mutant names)."""
    return path.removeprefix("src/").removesuffix(".py").replace("/", ".")


def function_lines(source: str) -> dict[str, int]:
    """Line of each function's ``def``, under mutmut's names: ``f`` and ``ClassǁmethodS``."""
    lines: dict[str, int] = {}
    for node in ast.parse(source).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lines[node.name] = node.lineno
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    lines[f"ǁ{node.name}ǁ{item.name}"] = item.lineno
    return lines


def locate(name: str, diff: str, def_lines: dict[str, int]) -> tuple[int | None, str, str]:
    """(source line, original line, mutated line) of a mutant from mutmut's function-relative diff."""
    func = re.sub(r"__mutmut_\d+$", "", name.rsplit(".", 1)[1])
    func = func[2:] if func.startswith("x_") else func[1:]  # mutmut's "x_f" and "xǁClassǁmethod"
    start = def_lines.get(func)
    hunk, offset, at, before, after = None, 0, 0, "", ""
    for line in diff.splitlines():
        if line.startswith("@@"):
            hunk = int(re.match(r"@@ -(\d+)", line).group(1))
            offset = 0
        elif hunk is None or line.startswith(("---", "+++")):
            continue
        elif line.startswith("-") and not before:
            before = line[1:].strip()
            at = hunk + offset
        elif line.startswith("+") and not after:
            after = line[1:].strip()
        elif not line.startswith("+"):
            offset += 1
    source_line = start + at - 1 if start is not None and before else None
    return source_line, before, after


def mutmut_run(work: Path, env: dict, children: int, niceness: int, names: list[str] | None = None) -> None:
    """``mutmut run`` in ``work`` (all mutants, or ``names``: exact names or fnmatch patterns)."""
    mutmut = str(Path(sys.executable).with_name("mutmut"))
    run = subprocess.run(["nice", "-n", str(niceness), mutmut, "run", "--max-children", str(children), *(names or [])],
                         cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if run.returncode != 0:
        raise SystemExit(f"mutation: mutmut failed in {work} (exit {run.returncode}): {run.stderr[-2000:]}")


def refresh_tests(work: Path, tests: list[str]) -> None:
    """Bring a finished run's copy up to this checkout's tests (and ``MODULES``' choice of them)."""
    shutil.copytree(ROOT / "tests/", work / "tests/", dirs_exist_ok=True,  # the copy's, as work_copy made it
                    ignore=shutil.ignore_patterns("__pycache__"))
    config = (work / "pyproject.toml").read_text()
    config = re.sub(r"^pytest_add_cli_args_test_selection = .*$",
                    lambda _: f"pytest_add_cli_args_test_selection = {json.dumps(tests)}", config, flags=re.M)
    (work / "pyproject.toml").write_text(config)


def run_module(key: str, work: Path, children: int, niceness: int, report_only: bool = False,
               sample: int | None = None, retest: bool = False) -> dict:
    from mutmut.mutation.diff_apply import get_diff_for_mutant
    from mutmut.stats import status_by_exit_code

    module, tests = MODULES[key]
    work = work_copy(work, module, tests)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # the mutants' copy, not ours
    env.update(MUJOCO_GL="egl", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    meta = work / "mutants" / (module + ".meta")
    if not report_only:
        print(f"{key}: mutmut in {work}", flush=True)
        if retest:
            # The survivors of a finished run, again, with this checkout's tests (after tests were added).
            if not meta.is_file():
                raise SystemExit(f"mutation: no finished run of {module} in {work} to re-test")
            refresh_tests(work, tests)
            codes = json.loads(meta.read_text())["exit_code_by_key"]
            names = sorted(n for n, c in codes.items() if c is not None and status_by_exit_code[c] in BAD)
            if names:
                mutmut_run(work, env, children, niceness, names)
        elif sample:
            # A seeded sample: first each function's mutant 1 (which makes mutmut list every mutant), then the rest
            # of the sample drawn from that list.
            if not meta.is_file():
                mutmut_run(work, env, children, niceness, [module_name(module) + ".*__mutmut_1"])
            names = sorted(json.loads(meta.read_text())["exit_code_by_key"])
            picked = [names[i] for i in sorted(random.Random(0).sample(range(len(names)), min(sample, len(names))))]
            mutmut_run(work, env, children, niceness, picked)
        else:
            mutmut_run(work, env, children, niceness)
    if not meta.is_file():
        raise SystemExit(f"mutation: no finished run of {module} in {work}; run without --report-only first")
    codes = json.loads(meta.read_text())["exit_code_by_key"]
    in_module = len(codes)
    def_lines = function_lines((ROOT / module).read_text())
    counts: dict[str, int] = {}
    codes = {name: code for name, code in codes.items() if code is not None}  # a sampled run leaves some unchecked
    survivors, equivalent, timeouts = [], [], []
    here = os.getcwd()
    os.chdir(work)  # mutmut reads its mutants relative to the folder it ran in
    try:
        diffs = {name: get_diff_for_mutant(name, path=Path(module)) for name, code in codes.items()
                 if status_by_exit_code[code] in BAD + ("timeout",)}
    finally:
        os.chdir(here)
    for name, code in codes.items():
        status = status_by_exit_code[code]
        if name in diffs:
            diff = diffs[name]
            line, before, after = locate(name, diff, def_lines)
            row = {"mutant": name, "status": status, "at": f"{module}:{line}", "was": before, "now": after}
            if status in BAD and EQUIVALENT.get(name, {}).get("mutated_line") == after:
                row["reason"] = EQUIVALENT[name]["reason"]
                equivalent.append(row)
                status = "equivalent"
            else:
                if KNOWN.get(name, {}).get("mutated_line") == after:
                    row["why"] = KNOWN[name]["why"]
                (timeouts if status == "timeout" else survivors).append(row)
        counts[status] = counts.get(status, 0) + 1
    total = len(codes)
    behaviour = total - counts.get("equivalent", 0)
    # the tests this run used, as work_copy wrote them into its pyproject
    config = (work / "pyproject.toml").read_text()
    ran_with = json.loads(re.search(r"^pytest_add_cli_args_test_selection = (.*)$", config, re.M).group(1))
    return {"module": module, "test_files": ran_with, "mutants": total, "mutants_in_module": in_module,
            "sampled": total < in_module, "counts": counts,
            "surviving": len(survivors), "surviving_fraction": round(len(survivors) / max(behaviour, 1), 4),
            "survivors": survivors, "equivalent": equivalent, "timeouts": timeouts}


def markdown(results: dict) -> str:
    rows = ["| module | mutants tested | killed | equivalent | surviving (of behaviour-changing) |",
            "| --- | ---: | ---: | ---: | ---: |"]
    for key, r in results["modules"].items():
        c = r["counts"]
        tested = f"{r['mutants']} of {r['mutants_in_module']} (sample)" if r.get("sampled") else r["mutants"]
        rows.append(f"| `{r['module']}` | {tested} | {c.get('killed', 0) + c.get('timeout', 0)} | "
                    f"{c.get('equivalent', 0)} | {r['surviving']} ({100 * r['surviving_fraction']:.1f}%) |")
    lines = [f"# Mutation testing (`{results['command']}`)", "", *rows, ""]
    for key, r in results["modules"].items():
        if r.get("commands"):
            lines.append(f"- `{r['module']}` from: " + "; then ".join(f"`{c}`" for c in r["commands"]))
    lines.append("")
    for key, r in results["modules"].items():
        for s in r["survivors"]:
            why = f": {s['why']}" if "why" in s else ""
            lines.append(f"- survives: `{s['at']}` `{s['was']}` -> `{s['now']}` ({s['status']}){why}")
        for s in r["equivalent"]:
            lines.append(f"- equivalent: `{s['at']}` `{s['was']}` -> `{s['now']}`: {s['reason']}")
    return "\n".join(lines) + "\n"


def shown_command(argv: list[str]) -> str:
    """The command line as the report shows it: the run's folder as DIR, another output file as FILE."""
    shown = list(argv)
    for i, arg in enumerate(shown[:-1]):
        if arg == "--work":
            shown[i + 1] = "DIR"
        elif arg == "--out":
            out = Path(shown[i + 1]).resolve()
            shown[i + 1] = str(out.relative_to(ROOT)) if out.is_relative_to(ROOT) else "FILE"
    return " ".join([".venv/bin/python benchmarks/mutation.py", *shown])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--modules", nargs="+", choices=list(MODULES), default=list(MODULES))
    parser.add_argument("--work", type=Path, help="folder for the mutated copies (kept; a temporary one if not given)")
    parser.add_argument("--children", type=int, default=1, help="mutants tested at once (default 1)")
    parser.add_argument("--nice", type=int, default=15, help="niceness of the mutation runs (default 15)")
    parser.add_argument("--out", type=Path, default=RESULTS / "mutation.json")
    parser.add_argument("--sample", type=int, help="test a seeded sample of this many mutants per module (a big "
                        "module's full run takes hours on 2 shared cores)")
    parser.add_argument("--retest", action="store_true",
                        help="re-test the surviving mutants of the finished runs in --work with this checkout's tests")
    parser.add_argument("--report-only", action="store_true",
                        help="only rewrite the report from the finished runs in --work (after editing the equivalents)")
    args = parser.parse_args(argv)
    try:
        import mutmut  # noqa: F401
    except ImportError:
        print("mutation: mutmut is not installed; install the extra: pip install '.[mutation]'", file=sys.stderr)
        return 2
    if (args.report_only or args.retest) and not args.work:
        print("mutation: --report-only and --retest need --work, the folder of the finished runs", file=sys.stderr)
        return 2
    base = args.work or Path(tempfile.mkdtemp(prefix="deixis-mutation-"))
    old = json.loads(args.out.read_text())["modules"] if args.out.is_file() else {}
    command = shown_command(list(argv if argv is not None else sys.argv[1:]))
    results = {"command": ".venv/bin/python benchmarks/mutation.py", "mutmut": __import__("mutmut").__version__,
               "modules": dict(old)}
    for key in args.modules:
        r = run_module(key, base / key.replace("/", "-"), args.children, args.nice, args.report_only, args.sample,
                       args.retest)
        # How this module's numbers were made: the run, and the re-test after tests were added, if any.
        runs = list(old.get(key, {}).get("commands", [])) if (args.report_only or args.retest) else []
        if not args.report_only:
            runs.append(command)
        r["commands"] = runs
        results["modules"][key] = r
        print(f"{key}: {r['mutants']} mutants, {r['surviving']} surviving ({100 * r['surviving_fraction']:.1f}%)",
              flush=True)
    results["modules"] = {k: results["modules"][k] for k in MODULES if k in results["modules"]}
    write_text_atomic(args.out, json.dumps(results, indent=1) + "\n")
    write_text_atomic(args.out.with_suffix(".md"), markdown(results))
    if not args.work:
        shutil.rmtree(base, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
