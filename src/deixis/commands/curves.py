"""``deixis curves RUN...``: learning curves (deterministic evaluations during training) of runs, in one PNG."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("curves", help="plot learning curves of training runs (imitation, held-out r_max, falls)",
                       description="Plot the periodic deterministic evaluations of training runs, one line per run. "
                                   "RUN is a run folder (its summary.json, or its checkpoint.pt while it still "
                                   "trains), a summary JSON file, or a bundled policy name (dm32, amp-fr, ...).")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folder, summary JSON or bundled policy name")
    p.add_argument("--out", default="out/training_curves.png", help="PNG to write (default: out/training_curves.png)")
    p.add_argument("--x", dest="x_axis", choices=("samples", "minutes"), default="samples",
                   help="x axis: training samples or training time (default: samples)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from deixis.fileio import check_figure_name, check_writable_folder
    from deixis.training.curves import load_run_summary, plot_learning_curves

    out = check_figure_name(args.out)
    check_writable_folder(out.parent, f"--out {out}")
    summaries = [load_run_summary(r) for r in args.runs]
    plot_learning_curves(summaries, out, x_axis=args.x_axis)
    for label, s in summaries:
        print(f"{label}: {len(s.get('eval_history', []))} evaluations, {s['samples'] / 1e6:.2f} M samples")
    print(f"wrote {out}")
    return 0
