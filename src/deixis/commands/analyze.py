"""``deixis analyze [DATASET] --out DIR``: segment a dataset, measure its movements, write the paper's
Tables I-II (Markdown, CSV, tables.json) and Figures 1-3 (PNG), and print the tables. The dataset itself is
left untouched unless --write-back asks to store the segments in its index."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("analyze", help="segment a dataset and write the paper's section III tables and figures",
                       description=__doc__)
    p.add_argument("dataset", nargs="?", default=None,
                   help="dataset folder (default: the default dataset: the shipped synthetic set, copied into a cache on first use)")
    p.add_argument("--out", default="out/analysis", help="output folder (default: out/analysis)")
    p.add_argument("--plane", choices=("sagittal", "3d"), default=None,
                   help="where the hand displacement whose peaks mark movements is measured (default: 3d; "
                        "sagittal as the paper words it, which needs --min-peak 0.1 for low side/back targets)")
    p.add_argument("--min-peak", type=float, default=None, metavar="M",
                   help="smallest hand displacement from rest (m) that counts as a movement (default: 0.15)")
    p.add_argument("--right-markers", default=None, metavar="LABELS",
                   help="C3D takes: comma-separated right-hand marker labels (default: RWRA,RWRB or RHAND ...)")
    p.add_argument("--left-markers", default=None, metavar="LABELS",
                   help="C3D takes: comma-separated left-hand marker labels (default: LWRA,LWRB or LHAND ...)")
    p.add_argument("--markers", default=None, metavar="ROLES",
                   help="marker takes: which markers are the finger, hand (wrist), elbow and head/eye, e.g. "
                        "finger=RFIN,hand=RHAND,elbow=RELB,head=HMD (right./left. prefixes name the arm; unprefixed "
                        "roles are the dominant arm's; A+B averages markers), or a YAML file of those keys "
                        "(default: recognised by name: RWRA/RHAND/RightHand..., RFIN/IndexTip..., RELB..., "
                        "RFHD+LFHD/HMD/Headset/Head)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--write-back", action="store_true",
                   help="store the segments (and selections carried over by target) in the dataset's dataset.json; "
                        "without it the dataset is never changed")
    p.add_argument("--no-write-back", action="store_true",
                   help="leave the dataset index untouched (the default; kept for old scripts)")
    p.add_argument("--check", action="store_true",
                   help="compare the segments with the dataset's ground_truth.json (synthetic sets); prints it and "
                        "writes ground_truth_check.json")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace
    from pathlib import Path

    from deixis.analysis import tables as tb
    from deixis.analysis.report import analyze_dataset, write_back, write_report
    from deixis.analysis.segment import SegmentationConfig
    from deixis.default_data import open_dataset
    from deixis.errors import DeixisError
    from deixis.fileio import check_writable_folder, staged_files

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise DeixisError(f"--out {out} is a file; give a folder")
    if args.write_back and args.no_write_back:
        raise DeixisError("--write-back and --no-write-back contradict each other; give one")
    check_writable_folder(out, f"--out {out}")
    ds = open_dataset(args.dataset)
    truth = ds.ground_truth() if args.check else None
    if args.check and truth is None:
        raise DeixisError(f"--check: dataset {ds.root} has no ground_truth.json (only synthetic sets do)")
    config = SegmentationConfig()
    if args.plane:
        config = replace(config, plane=args.plane)
    if args.min_peak is not None:
        config = replace(config, min_peak=args.min_peak)  # checked by SegmentationConfig
    markers: dict = {}
    if args.markers:
        from deixis.analysis.roles import parse_roles

        markers = parse_roles(args.markers, str(getattr(ds, "info", {}).get("dominant_hand", "right")))
    for hand, labels in (("right", args.right_markers), ("left", args.left_markers)):
        if labels:
            markers.setdefault(hand, {})["hand"] = [x.strip() for x in labels.split(",") if x.strip()]
    analysis = analyze_dataset(ds, config, markers=markers or None)
    check = None
    with staged_files(out) as stage:  # the report, tables and figures replace an earlier report's together
        data = write_report(analysis, stage, figures=not args.no_figures)
        if args.check:
            import json

            from deixis.analysis.validate import compare_with_ground_truth
            from deixis.fileio import write_text_atomic

            check = compare_with_ground_truth(analysis, truth)
            write_text_atomic(stage / "ground_truth_check.json", json.dumps(check, indent=1) + "\n")
    print(tb.tables_i_ii_markdown(data))
    print("\n" + tb.extra_metrics_markdown(data))
    for note in analysis.notes:
        print(f"note: {note}")
    if check is not None:
        from deixis.analysis.validate import format_check

        print(format_check(check))
    if args.write_back:
        n = write_back(ds, analysis)
        print(f"segments of {n} takes written to {ds.root / 'dataset.json'}")
    print(f"report: {out / 'report.md'}")
    return 0
