"""``deixis train CONFIG``: train a policy for a named experiment (or a YAML file) into an output folder;
``--seeds`` trains several seeds (on Ray when it is installed) and summarises them."""

from __future__ import annotations

import argparse

from deixis.commands import seed


def register(sub: argparse._SubParsersAction) -> None:
    from deixis.experiments import ALIASES, experiment_names

    aliases = ", ".join(f"{a} = {b}" for a, b in ALIASES.items())
    p = sub.add_parser("train", help="train a pointing policy (PPO, DeepMimic or AMP) for an experiment",
                       description=f"Train a policy for an experiment: a bundled name ({', '.join(experiment_names())};"
                                   f" {aliases}) or a YAML file (the ablations: configs/ablations/NAME.yaml). Writes "
                                   "checkpoint.pt, policy.pt, tb/ (TensorBoard) and summary.json into --out, and "
                                   "policy_best.pt: the policy of the best check on the held-out split. Ctrl-C saves; "
                                   "--resume continues. With --seeds, one such folder per seed (--out/seed<N>), "
                                   "runs.json (each metric's mean, sd and CI95 over the seeds) and curves.png "
                                   "(learning curves with their spread).")
    p.add_argument("config", metavar="CONFIG", help="experiment name or YAML path")
    p.add_argument("--out", default=None, help="output folder (default: runs/<experiment name>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    p.add_argument("--seed", type=seed, default=None, help="random seed (default: the config's train.seed)")
    add_budget_arguments(p)
    p.add_argument("--sim-threads", type=int, default=None,
                   help="MuJoCo threads (sim.physics.nthread; 0 = all CPUs); results do not depend on it")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_multirun_arguments(p, seeds_help="train these seeds, e.g. 0-4 or 0,3,7: as Ray tasks when Ray is installed, "
                                         "otherwise one after another")
    p.set_defaults(func=run)


def add_budget_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--samples", type=int, default=None, help="override the sample budget (train.total_samples)")
    p.add_argument("--minutes", type=float, default=None,
                   help="stop after this much training time (resumed time included) or at the sample budget, "
                        "whichever comes first; raise the budget with --samples to train for the full time")


def add_multirun_arguments(p: argparse.ArgumentParser, seeds_help: str) -> None:
    p.add_argument("--seeds", default=None, metavar="SEEDS", help=seeds_help)
    p.add_argument("--ray", default=None, metavar="ADDRESS",
                   help="run on the Ray cluster at ADDRESS (see `ray start --head`; default: a local one)")
    p.add_argument("--cpus-per-run", type=int, default=1, metavar="N",
                   help="CPUs each run takes; a config's 'all CPUs' thread counts become N, so a run's numbers do "
                        "not depend on the machine it lands on (default: 1)")
    p.add_argument("--sequential", action="store_true", help="run one after another in this process, without Ray")


def check_budget(args: argparse.Namespace) -> None:
    from deixis.errors import DeixisError

    if args.samples is not None and args.samples < 1:
        raise DeixisError(f"--samples must be at least 1, got {args.samples}")
    if args.minutes is not None and not args.minutes > 0:
        raise DeixisError(f"--minutes must be positive, got {args.minutes}")


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from deixis.errors import DeixisError
    from deixis.experiments import load_experiment
    from deixis.fileio import check_writable_folder
    from deixis.multirun import train_one
    from deixis.training.trainer import CHECKPOINT_FILE

    check_budget(args)
    if args.seeds is not None:
        if args.seed is not None:
            raise DeixisError("give either --seed (one run) or --seeds (several), not both")
        return run_many(args, grid=[{}])
    if args.ray is not None or args.sequential:
        raise DeixisError("--ray and --sequential place several runs: give them with --seeds")
    exp = load_experiment(args.config)
    if args.seed is not None:
        exp.train.seed = args.seed
    if args.samples is not None:
        exp.train.total_samples = args.samples
    if args.sim_threads is not None:
        if args.sim_threads < 0:
            raise DeixisError(f"--sim-threads must be 0 (all CPUs) or more, got {args.sim_threads}")
        exp.sim = exp.sim.with_updates(nthread=args.sim_threads)
    exp.check(f"experiment {exp.name}")  # again, with the command-line overrides
    out = Path(args.out) if args.out else Path("runs") / exp.name
    # Everything that can refuse the run is checked before any folder is made.
    if out.exists() and not out.is_dir():
        raise DeixisError(f"--out {out} is a file; give a folder")
    if args.resume and not (out / CHECKPOINT_FILE).is_file():
        raise DeixisError(f"--resume: {out} holds no {CHECKPOINT_FILE} to continue from; train without --resume "
                          "or give the run's folder with --out")
    if not args.resume and (out / CHECKPOINT_FILE).exists():
        raise DeixisError(f"{out} already holds a run; use --resume to continue it or choose another --out")
    check_writable_folder(out, f"--out {out}")
    summary = train_one(exp, out, resume=args.resume, minutes=args.minutes, progress=not args.no_progress)
    if not summary.get("interrupted"):
        print(json.dumps(summary, indent=2))
        print(f"policy: {out / 'policy.pt'}")
        best = summary.get("best_check")
        if best is not None:
            print(f"best check on {best['heldout_split']}: r_max {best['heldout_r_max'][0]:.4f} at "
                  f"{best['samples']:,} samples: {out / 'policy_best.pt'}")
    return 0


def run_many(args: argparse.Namespace, grid: list[dict], kind: str = "seeds") -> int:
    """Several runs (seeds x grid points) of one experiment as Ray tasks or one after another, then the summary
    over each point's seeds (runs.json, or tune.json over the points) and banded curves. Shared with ``tune``."""
    import json
    from pathlib import Path

    from deixis.errors import DeixisError
    from deixis.experiments import load_experiment
    from deixis.fileio import check_writable_folder, write_text_atomic
    from deixis.multirun import (RUNS_SUMMARY_FILE, TUNE_SUMMARY_FILE, RunSpec, format_table, parse_seeds,
                                 point_name, run_all, run_state, summary_over_runs, write_curves)
    from deixis.provenance import command_line

    if args.cpus_per_run < 1:
        raise DeixisError(f"--cpus-per-run must be at least 1, got {args.cpus_per_run}")
    if args.sequential and args.ray:
        raise DeixisError("--sequential runs without Ray; drop --ray ADDRESS or --sequential")
    base = load_experiment(args.config)
    seeds = parse_seeds(args.seeds) if args.seeds is not None else [base.train.seed]
    out = Path(args.out) if args.out else Path("runs") / (base.name if kind == "seeds" else f"{base.name}-tune")
    if out.exists() and not out.is_dir():
        raise DeixisError(f"--out {out} is a file; give a folder")
    config = str(Path(args.config).resolve()) if Path(args.config).exists() else args.config
    extra = {}
    if args.samples is not None:
        extra["train.total_samples"] = args.samples
    if getattr(args, "sim_threads", None) is not None:
        extra["sim.physics.nthread"] = args.sim_threads
    command = command_line()
    points = []
    for settings in grid:
        folder = out / point_name(settings) if settings else out
        values = {k: v for k, (_, v) in settings.items()}
        specs = [RunSpec(config, str((folder / f"seed{seed}").resolve()),
                         tuple({**values, **extra, "train.seed": seed}.items()), args.cpus_per_run, args.minutes,
                         command, label={"seed": seed, **{k: t for k, (t, _) in settings.items()}})
                 for seed in seeds]
        points.append((settings, folder, specs))
    all_specs = [s for _, _, specs in points for s in specs]
    # Everything that can refuse the runs is checked before any folder is made or any run starts.
    started = []
    for spec in all_specs:
        state = run_state(spec.experiment(), Path(spec.out))
        if state != "new" and not args.resume:
            started.append(spec.out)
    if started:
        raise DeixisError(f"{started[0]} already holds a run; use --resume to continue the runs or choose "
                          "another --out")
    check_writable_folder(out, f"--out {out}")
    summaries = run_all(all_specs, address=args.ray, use_ray=not args.sequential, progress=not args.no_progress)
    by_run = dict(zip((s.out for s in all_specs), summaries))
    groups, tune = [], []
    for settings, folder, specs in points:
        runs = [by_run[s.out] for s in specs]
        result = summary_over_runs(specs, runs)
        write_text_atomic(folder / RUNS_SUMMARY_FILE, json.dumps(result, indent=2))
        title = f"{base.name} {point_name(settings)}".strip() + f": {len(runs)} runs (seeds {args.seeds or seeds[0]})"
        print(format_table(title, result["metrics"]))
        groups.append((folder.name if settings else base.name, runs))
        tune.append({"settings": {k: v for k, (_, v) in settings.items()}, "folder": str(folder),
                     "metrics": result["metrics"]})
    if kind == "tune":
        rank = "heldout_r_max" if all("heldout_r_max" in t["metrics"] for t in tune) else "eval_imitation_reward"
        tune.sort(key=lambda t: -t["metrics"].get(rank, {}).get("mean", float("-inf")))
        write_text_atomic(out / TUNE_SUMMARY_FILE, json.dumps({"experiment": base.name, "seeds": seeds,
                                                               "ranked_by": f"mean {rank} over seeds",
                                                               "points": tune}, indent=2))
        print(f"best by mean {rank}: {tune[0]['folder']}")
        print(f"summary: {out / TUNE_SUMMARY_FILE}")
    else:
        print(f"summary: {out / RUNS_SUMMARY_FILE}")
    print(f"curves: {write_curves(out, groups)}")
    return 0
