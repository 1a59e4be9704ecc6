"""``deixis curves RUN...``: learning curves (deterministic evaluations during training) of runs, in one PNG."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("curves", help="plot learning curves of training runs (imitation, held-out r_max, falls)",
                       description="Plot the periodic deterministic evaluations of training runs, one line per run. "
                                   "RUN is a run folder (its summary.json, or its checkpoint.pt while it still "
                                   "trains), a summary JSON file, or a bundled policy name (dm32, amp-fr, ...). "
                                   "A folder of runs (`deixis train --seeds`) is drawn as their mean with a band "
                                   "of one sd; a folder of such folders (`deixis tune`) as a band each.")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folder, summary JSON or bundled policy name")
    p.add_argument("--out", default="out/training_curves.png", help="PNG to write (default: out/training_curves.png)")
    p.add_argument("--x", dest="x_axis", choices=("samples", "minutes"), default="samples",
                   help="x axis: training samples or training time (default: samples)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from deixis.fileio import check_figure_name, check_writable_folder
    from deixis.training.curves import load_runs, plot_learning_curves

    out = check_figure_name(args.out)
    check_writable_folder(out.parent, f"--out {out}")
    groups = [g for r in args.runs for g in load_runs(r)]
    plot_learning_curves(groups, out, x_axis=args.x_axis)
    for label, runs in groups:
        s = runs[0]
        what = f"{len(runs)} runs, " if len(runs) > 1 else ""
        print(f"{label}: {what}{len(s.get('eval_history', []))} evaluations, {s['samples'] / 1e6:.2f} M samples")
    print(f"wrote {out}")
    return 0
