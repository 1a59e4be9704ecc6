"""Time to skill: how many minutes (and samples) of training an experiment needs before its held-out r_max on the
validation split first reaches a threshold and then stays there over the next evaluations.

    .venv/bin/python benchmarks/time_to_skill.py amp-fr [--seeds 3] [--threshold R] [--eval-every 20]
        [--stay 3] [--max-minutes 20] [--runs DIR] [--out FILE]
    .venv/bin/python benchmarks/time_to_skill.py --compare A.json B.json [...] --out FIGURE.png

For each seed it trains the experiment in-process (the trainer's own iteration and deterministic check, the
check's time not counted as training), evaluates every ``--eval-every`` iterations on the experiment's
``train.eval_split`` (``val`` unless set), and stops a seed once the criterion holds or at ``--max-minutes``.
The threshold defaults to the recordings' own r_max on that split under the experiment's pointing rule (the
same protocol, with the recorded movements in place of the policy). It prints a table (median over seeds, a
seed that never reached it counted as slower than all that did, and the range of those that did), writes JSON
(default ``benchmarks/results/time_to_skill_<experiment>.json``) and a figure of the curves beside it (``.png``).
Finished seeds are kept in the JSON, so an interrupted run goes on with the next.

``--compare`` trains nothing: it reads result files of this script (measured on the same machine) and prints
one table row per experiment, with its training speed, the minutes until a seed first touched the threshold
(held or not) and the r_max of each seed's last 3 checks, and draws their curves against minutes and against
samples side by side, so that a faster experiment can be told from one that learns more per sample.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

import numpy as np

from deixis.fileio import atomic_path, write_text_atomic
from deixis.provenance import environment_record

ROOT = Path(__file__).resolve().parents[1]


def recordings_r_max(exp, split: str) -> float:
    """Mean over the split's recorded movements of their best pointing reward under the experiment's rule."""
    from deixis.body import humanoid
    from deixis.default_data import open_dataset
    from deixis.evaluation.protocol import CONTROL_HZ, DEFAULT_HORIZON, episodes_from_clips
    from deixis.pointing import pointing_reward, pose_pointing_angle

    ds = open_dataset(exp.data.dataset, progress=False)
    dt = 1.0 / CONTROL_HZ
    best = []
    for ep in episodes_from_clips(ds.selection_clips(split)):
        pose = humanoid().fk(*ep.reference.sample(np.arange(ep.steps(DEFAULT_HORIZON, dt, exp.sim.reward.pointing_rule) + 1) * dt))
        angle = pose_pointing_angle(pose, ep.hand, ep.target, exp.sim.reward.pointing_rule)
        best.append(float(np.max(pointing_reward(angle, exp.sim.reward.pointing_variant))))
    return float(np.mean(best))


def first_skilled(evaluations: list[dict], threshold: float, stay: int) -> dict | None:
    """The first evaluation whose r_max reaches ``threshold`` and whose next ``stay`` evaluations do too."""
    values = [e["r_max"] for e in evaluations]
    for i in range(len(values) - stay):
        if all(v >= threshold for v in values[i:i + stay + 1]):
            return evaluations[i]
    return None


def train_seed(name: str, seed: int, eval_every: int, threshold: float, stay: int, max_minutes: float,
               run_dir: Path) -> dict:
    from tqdm import tqdm

    from deixis.evaluation.training_check import TrainingCheck
    from deixis.experiments import load_experiment
    from deixis.training.trainer import Trainer, reference_clips

    exp = load_experiment(name)
    exp.train.seed = seed
    clips = reference_clips(exp.data)
    check = TrainingCheck(exp, clips, exp.train.eval_split)
    if check.split is None:
        sys.exit(f"time_to_skill: the dataset has no {exp.train.eval_split!r} split to check on")
    trainer = Trainer(exp, run_dir, clips=clips, progress=False, tensorboard=False, evaluate=check)
    evaluations: list[dict] = []
    bar = tqdm(total=round(60 * max_minutes), desc=f"{name} seed {seed}", unit="s", dynamic_ncols=True)
    skilled = None
    try:
        while trainer.counters.iteration < exp.train.iterations:
            trainer.iterate()
            bar.n = min(bar.total, round(trainer.counters.wall_seconds))
            bar.refresh()
            if trainer.counters.iteration % eval_every == 0:
                result = trainer.evaluate()
                evaluations.append({"iteration": trainer.counters.iteration, "samples": trainer.counters.samples,
                                    "minutes": round(trainer.counters.wall_seconds / 60.0, 3),
                                    "r_max": result["heldout_r_max"][0], "fall_rate": result["heldout_fall_rate"]})
                bar.set_postfix_str(f"val r_max {evaluations[-1]['r_max']:.3f}")
                skilled = first_skilled(evaluations, threshold, stay)
                if skilled is not None:
                    break
            if trainer.counters.wall_seconds >= 60.0 * max_minutes:
                break
    finally:
        bar.close()
        trainer.env.close()
    return {"seed": seed, "skilled": skilled, "evaluations": evaluations,
            "trained_minutes": round(trainer.counters.wall_seconds / 60.0, 2), "samples": trainer.counters.samples}


def censored_median(values: list[float], seeds: int) -> float | None:
    """The median over all seeds, those that never reached the threshold counted as later than any that did:
    known when more than half reached it, else None."""
    median = statistics.median([*values, *[math.inf] * (seeds - len(values))])
    return None if math.isinf(median) else median


def summary_row(name: str, seeds: list[dict], threshold: float) -> dict:
    reached = [s["skilled"] for s in seeds if s["skilled"] is not None]
    minutes = [r["minutes"] for r in reached]
    samples = [r["samples"] for r in reached]
    return {"experiment": name, "threshold": round(threshold, 4), "seeds": len(seeds), "reached": len(reached),
            "median_minutes": censored_median(minutes, len(seeds)),
            "minutes_range": [min(minutes), max(minutes)] if minutes else None,
            "median_samples": censored_median(samples, len(seeds)),
            "samples_range": [min(samples), max(samples)] if samples else None}


def table(row: dict, max_minutes: float) -> str:
    def cell(median, rng, fmt):
        if rng is None:
            return f"not within {max_minutes:g} min"
        text = "-" if median is None else format(median, fmt)
        return f"{text} ({format(rng[0], fmt)}-{format(rng[1], fmt)})"

    return ("| experiment | threshold (val r_max) | seeds reaching it | minutes, median (range) | samples, median (range) |\n"
            "| --- | --- | --- | --- | --- |\n"
            f"| {row['experiment']} | {row['threshold']:.3f} | {row['reached']}/{row['seeds']} | "
            f"{cell(row['median_minutes'], row['minutes_range'], '.1f')} | "
            f"{cell(row['median_samples'], row['samples_range'], ',.0f')} |")


def plot(seeds: list[dict], threshold: float, name: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for s in seeds:
        ev = s["evaluations"]
        ax.plot([e["minutes"] for e in ev], [e["r_max"] for e in ev], marker=".", label=f"seed {s['seed']}")
        if s["skilled"]:
            ax.axvline(s["skilled"]["minutes"], color=ax.lines[-1].get_color(), ls=":", lw=1)
    ax.axhline(threshold, color="k", ls="--", lw=1, label=f"recordings' r_max {threshold:.3f}")
    ax.set_xlabel("training time (min, checks not counted)")
    ax.set_ylabel("held-out r_max (validation)")
    ax.set_title(f"{name}: time to skill")
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def samples_per_second(seeds: list[dict]) -> float:
    """Median over seeds of training samples per second (checks not counted)."""
    return statistics.median(s["samples"] / (60.0 * s["trained_minutes"]) for s in seeds)


def compare(paths: list[Path], figure: Path) -> int:
    results = []
    for path in paths:
        try:
            result = json.loads(path.read_text())
            seeds = result["per_seed"]
            results.append((summary_row(result["summary"]["experiment"], seeds, result["summary"]["threshold"]),
                            result["settings"], seeds))
        except (OSError, ValueError, KeyError) as err:
            sys.exit(f"time_to_skill: {path} is not a result file of this script ({err}); run it for an experiment first")
    thresholds = {round(summary["threshold"], 4) for summary, _, _ in results}
    if len(thresholds) > 1:
        sys.exit(f"time_to_skill: the files use different thresholds ({sorted(thresholds)}); compare like with like")
    threshold = thresholds.pop()
    rows = [table(summary, settings["max_minutes"]).splitlines() for summary, settings, _ in results]
    # Where no seed holds the threshold, two looser readings still tell experiments apart: when a seed first
    # touched it, and where each seed ended (its last 3 checks).
    print(rows[0][0] + " samples/s | first reached, min | r_max, last 3 checks |")
    print(rows[0][1] + " --- | --- | --- |")
    for row, (_, _, seeds) in zip(rows, results):
        first = [first_skilled(s["evaluations"], threshold, stay=0) for s in seeds]  # touched, held or not
        touched = [e["minutes"] for e in first if e is not None]
        ends = [statistics.mean(e["r_max"] for e in s["evaluations"][-3:]) for s in seeds]
        first_text = (f"{statistics.median(touched):.1f} ({min(touched):.1f}-{max(touched):.1f}), "
                      f"{len(touched)}/{len(seeds)}" if touched else "never")
        print(row[2] + f" {samples_per_second(seeds):,.0f} | {first_text} | "
                       f"{statistics.median(ends):.3f} ({min(ends):.3f}-{max(ends):.3f}) |")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for colour, (summary, _, seeds) in zip(plt.rcParams["axes.prop_cycle"].by_key()["color"], results):
        for i, s in enumerate(seeds):
            ev = s["evaluations"]
            label = f"{summary['experiment']} ({len(seeds)} seed{'s' * (len(seeds) != 1)})" if i == 0 else None
            axes[0].plot([e["minutes"] for e in ev], [e["r_max"] for e in ev], color=colour, marker=".", lw=1,
                         label=label)
            axes[1].plot([e["samples"] / 1e6 for e in ev], [e["r_max"] for e in ev], color=colour, marker=".",
                         lw=1)
    for ax, xlabel in zip(axes, ("training time (min, checks not counted)", "training samples (M)")):
        ax.axhline(threshold, color="k", ls="--", lw=1)
        ax.set_xlabel(xlabel)
    axes[0].set_ylabel("held-out r_max (validation)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"time to skill (dashed: the recordings' r_max {threshold:.3f})", fontsize=10)
    fig.tight_layout()
    with atomic_path(figure) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    print(f"\nwritten: {figure}")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("experiment", nargs="?")
    p.add_argument("--compare", nargs="+", type=Path, default=None, metavar="JSON",
                   help="compare result files of this script instead of training (the figure goes to --out)")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--threshold", type=float, default=None, help="default: the recordings' r_max on the split")
    p.add_argument("--eval-every", type=int, default=20, help="iterations between checks (default 20: ~82k samples)")
    p.add_argument("--stay", type=int, default=3, help="further checks that must stay at the threshold")
    p.add_argument("--max-minutes", type=float, default=20.0, help="training minutes per seed at most")
    p.add_argument("--runs", default=None, help="folder for the runs (default: a temporary one)")
    p.add_argument("--out", default=None, help="JSON file (default: benchmarks/results/time_to_skill_<exp>.json)")
    args = p.parse_args(argv)
    if args.compare is not None:
        if args.experiment is not None or not args.out or not args.out.endswith(".png"):
            sys.exit("time_to_skill: --compare takes result files and --out FIGURE.png, and no experiment")
        return compare(args.compare, Path(args.out))
    if args.experiment is None:
        sys.exit("time_to_skill: give an experiment to train, or --compare with result files")
    for flag in ("seeds", "eval_every"):
        if getattr(args, flag) < 1:
            sys.exit(f"time_to_skill: --{flag.replace('_', '-')} must be at least 1")
    if args.stay < 0 or not args.max_minutes > 0:
        sys.exit("time_to_skill: --stay must be 0 or more and --max-minutes positive")

    import tempfile

    from deixis.experiments import load_experiment

    exp = load_experiment(args.experiment)
    out = Path(args.out) if args.out else ROOT / "benchmarks" / "results" / f"time_to_skill_{exp.name}.json"
    threshold = args.threshold if args.threshold is not None else recordings_r_max(exp, exp.train.eval_split)
    previous = json.loads(out.read_text()) if out.is_file() else {}
    settings = {"threshold": round(threshold, 4), "eval_every": args.eval_every, "stay": args.stay,
                "max_minutes": args.max_minutes}
    done = previous.get("per_seed", []) if previous.get("settings") == settings else []
    runs = Path(args.runs) if args.runs else Path(tempfile.mkdtemp(prefix="time-to-skill-"))
    seeds = [s for s in done if s["seed"] < args.seeds]
    for seed in range(args.seeds):
        if any(s["seed"] == seed for s in seeds):
            continue
        run_dir = runs / f"{exp.name}-seed{seed}"
        if run_dir.exists():
            import shutil

            shutil.rmtree(run_dir)
        seeds.append(train_seed(args.experiment, seed, args.eval_every, threshold, args.stay, args.max_minutes,
                                run_dir))
        seeds.sort(key=lambda s: s["seed"])
        row = summary_row(exp.name, seeds, threshold)
        write_text_atomic(out, json.dumps({"summary": row, "settings": settings, "per_seed": seeds,
                                           "environment": environment_record()}, indent=1) + "\n")
    row = summary_row(exp.name, seeds, threshold)
    plot(seeds, threshold, exp.name, out.with_suffix(".png"))
    print(table(row, args.max_minutes))
    print(f"\nwritten: {out} and {out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
