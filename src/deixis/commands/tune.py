"""``deixis tune CONFIG --grid KEY=V1,V2 ...``: train every combination of some settings (and seeds), on Ray when
it is installed, and rank the combinations by their mean held-out r_max over seeds."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    from deixis.commands.train import add_budget_arguments, add_multirun_arguments

    p = sub.add_parser("tune", help="train a grid of settings (x seeds) of an experiment and rank them",
                       description="Train every combination of the --grid settings of an experiment (bundled name "
                                   "or YAML file), each for every seed of --seeds, into --out/<settings>/seed<N> "
                                   "(usual run folders). Writes runs.json per combination, tune.json (the "
                                   "combinations ranked by mean held-out r_max over seeds, with sd and CI95) and "
                                   "curves.png (a band per combination). Runs are Ray tasks when Ray is "
                                   "installed; rerun with --resume to continue.")
    p.add_argument("config", metavar="CONFIG", help="experiment name or YAML path")
    p.add_argument("--grid", action="append", required=True, metavar="SECTION.KEY=V1,V2",
                   help="a setting and its values, e.g. ppo.learning_rate=1e-4,3e-4 (repeat for more settings; "
                        "a list value in brackets: ppo.actor_hidden=[64,64],[128,128])")
    p.add_argument("--out", default=None, help="output folder (default: runs/<experiment name>-tune)")
    p.add_argument("--resume", action="store_true", help="continue the runs in --out from their checkpoints")
    add_budget_arguments(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_multirun_arguments(p, seeds_help="seeds of every combination, e.g. 0-2 (default: the config's train.seed)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from deixis.commands.train import check_budget, run_many
    from deixis.multirun import parse_grid

    check_budget(args)
    return run_many(args, grid=parse_grid(args.grid), kind="tune")
