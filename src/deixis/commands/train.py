"""``deixis train CONFIG``: train a policy for a named experiment (or a YAML file) into an output folder."""

from __future__ import annotations

import argparse

from deixis.commands import seed


def register(sub: argparse._SubParsersAction) -> None:
    from deixis.experiments import experiment_names

    p = sub.add_parser("train", help="train a pointing policy (PPO, DeepMimic or AMP) for an experiment",
                       description=f"Train a policy for an experiment: a bundled name ({', '.join(experiment_names())}"
                                   ") or a YAML file. Writes checkpoint.pt, policy.pt, tb/ (TensorBoard) and "
                                   "summary.json into --out, and policy_best.pt: the policy of the best check on the held-out "
                                   "split. Ctrl-C saves; --resume continues.")
    p.add_argument("config", metavar="CONFIG", help="experiment name or YAML path")
    p.add_argument("--out", default=None, help="output folder (default: runs/<experiment name>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    p.add_argument("--seed", type=seed, default=None, help="random seed (default: the config's train.seed)")
    p.add_argument("--samples", type=int, default=None, help="override the sample budget (train.total_samples)")
    p.add_argument("--minutes", type=float, default=None,
                   help="stop after this much training time (resumed time included) or at the sample budget, "
                        "whichever comes first; raise the budget with --samples to train for the full time")
    p.add_argument("--sim-threads", type=int, default=None,
                   help="MuJoCo threads (sim.nthread; 0 = all CPUs); results do not depend on it")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from deixis.errors import DeixisError
    from deixis.evaluation.training_check import TrainingCheck
    from deixis.experiments import load_experiment
    from deixis.fileio import check_writable_folder
    from deixis.training.trainer import CHECKPOINT_FILE, Trainer, reference_clips, training_record

    exp = load_experiment(args.config)
    if args.seed is not None:
        exp.train.seed = args.seed
    if args.samples is not None:
        if args.samples < 1:
            raise DeixisError(f"--samples must be at least 1, got {args.samples}")
        exp.train.total_samples = args.samples
    if args.sim_threads is not None:
        if args.sim_threads < 0:
            raise DeixisError(f"--sim-threads must be 0 (all CPUs) or more, got {args.sim_threads}")
        exp.sim = exp.sim.with_updates(nthread=args.sim_threads)
    if args.minutes is not None and not args.minutes > 0:
        raise DeixisError(f"--minutes must be positive, got {args.minutes}")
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
    clips = reference_clips(exp.data)
    # Training and evaluation are independent packages: the command hands the trainer its check.
    check = TrainingCheck(exp, clips, exp.train.eval_split)
    if check.split is None and exp.data.source == "dataset":
        print(f"deixis: note: the dataset has no {exp.train.eval_split!r} selection, so the periodic check covers "
              "imitation only (`deixis data selections DATASET` builds train/val/test)")
    trainer = Trainer(exp, out, clips=clips, progress=not args.no_progress, evaluate=check,
                      record=training_record(exp, clips, eval_split=check.split))
    summary = trainer.train(resume=args.resume, max_minutes=args.minutes)
    if not summary.get("interrupted"):
        print(json.dumps(summary, indent=2))
        print(f"policy: {out / 'policy.pt'}")
        best = summary.get("best_check")
        if best is not None:
            print(f"best check on {best['heldout_split']}: r_max {best['heldout_r_max'][0]:.4f} at "
                  f"{best['samples']:,} samples: {out / 'policy_best.pt'}")
    return 0
