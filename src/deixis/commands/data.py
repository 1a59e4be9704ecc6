"""``deixis data``: make, import, export and describe dataset folders."""

from __future__ import annotations

import argparse

from deixis.commands import add_bvh_options, bvh_options, seed


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("data", help="make, import, export and describe pointing datasets")
    dsub = p.add_subparsers(dest="data_command", metavar="ACTION", required=True)

    s = dsub.add_parser("synth", help="generate the synthetic pointing dataset")
    s.add_argument("--out", required=True, help="output dataset folder")
    s.add_argument("--seed", type=seed, default=0, help="random seed (same seed, same bytes; default 0)")
    s.add_argument("--distribution", choices=("paper", "sphere", "sighting"), default="paper",
                   help="paper: the paper's structure and kinematics (the default dataset); sphere: those movements "
                        "with skewed strokes plus generated ones at -75..+75 degrees elevation all around; sighting: the "
                        "paper's movements with sighting apexes (arm line and eye line agree)")
    s.add_argument("--force", action="store_true", help="replace an existing dataset folder")
    s.set_defaults(func=run_synth)

    i = dsub.add_parser("import", help="build a dataset from a folder of BVH/C3D takes, targets.csv and transcripts")
    i.add_argument("src", help="folder with *.bvh / *.c3d / *.npz takes, targets.csv and optional transcript CSVs")
    i.add_argument("--out", required=True, help="output dataset folder")
    i.add_argument("--task", default="single", choices=("single", "selection", "point_and_place"),
                   help="task of the imported takes (default single)")
    i.add_argument("--force", action="store_true", help="replace an existing dataset folder")
    add_bvh_options(i)
    c = i.add_argument_group("CSV marker takes, one header row or Motive/Vicon exports (--unit and --up apply "
                             "to them too; default for exports: the file's unit, Motive y up, Vicon z up)")
    c.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="resample CSV takes to this rate (default: the rate an export states, else the median "
                        "rate of their timestamps)")
    c.add_argument("--handedness", choices=("right", "left"), default=None,
                   help="handedness of the CSV takes' axes (Unity: left, with --up y; default right)")
    c.add_argument("--targets-frame", choices=("actor", "lab"), default=None,
                   help="targets.csv positions: actor frame in metres, or the marker CSVs' lab frame and units "
                        "(default: lab when every take is a marker CSV)")
    i.set_defaults(func=run_import)

    e = dsub.add_parser("export", help="write every take of a dataset as BVH (for Blender)")
    e.add_argument("dataset", nargs="?", default=None, help="dataset folder (default: the default dataset)")
    e.add_argument("--bvh", required=True, metavar="OUT", help="output folder for the .bvh files")
    e.set_defaults(func=run_export)

    n = dsub.add_parser("info", help="describe a dataset: takes, movements, selections")
    n.add_argument("dataset", nargs="?", default=None, help="dataset folder (default: the default dataset)")
    n.set_defaults(func=run_info)

    q = dsub.add_parser("selections", help="(re)build a dataset's train/val/test and experiment selections and "
                                          "write them into its index")
    q.add_argument("dataset", help="dataset folder (an imported one after segmentation, for instance)")
    q.add_argument("--seed", type=seed, default=0, help="seed of the held-out draws (default 0)")
    q.set_defaults(func=run_selections)

    f = dsub.add_parser("plot", help="overview figure: target positions and hand-speed profiles")
    f.add_argument("dataset", nargs="?", default=None, help="dataset folder (default: the default dataset)")
    f.add_argument("--out", required=True, help="output image (.png, .pdf, .svg, .jpg or .jpeg)")
    f.set_defaults(func=run_plot)

    w = dsub.add_parser("where", help="print the default dataset's location")
    w.set_defaults(func=run_where)


def run_synth(args: argparse.Namespace) -> int:
    import sys

    from deixis.synth import generate_dataset

    # Progress bars only on a terminal: in a log or a script, stderr holds just the outcome.
    ds = generate_dataset(args.out, seed=args.seed, force=args.force, progress=sys.stderr.isatty(),
                          distribution=args.distribution)
    print(f"wrote {ds}")
    return 0


def run_import(args: argparse.Namespace) -> int:
    import sys

    from deixis.dataset.importer import import_folder

    csv_options = {"rate": args.rate, "unit": args.unit, "up": args.up, "handedness": args.handedness}
    ds = import_folder(args.src, args.out, task=args.task, force=args.force, bvh_options=bvh_options(args),
                       progress=sys.stderr.isatty(), csv_options=csv_options, targets_frame=args.targets_frame)
    print(f"wrote {ds}; movements are not segmented yet")
    return 0


def run_export(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tqdm import tqdm

    from deixis.default_data import open_dataset
    from deixis.fileio import check_writable_folder, staged_files
    from deixis.motion.bvh import write_bvh

    out = Path(args.bvh)
    check_writable_folder(out, f"--bvh {out}")
    ds = open_dataset(args.dataset)
    names = [n for n in ds.take_names() if ds.take_entry(n).kind == "motion"]
    with staged_files(out) as stage:  # every take's file, moved in together
        for name in tqdm(names, desc="export", unit="take"):
            write_bvh(ds.load_take(name), stage / f"{name}.bvh")
    print(f"wrote {len(names)} BVH files to {out}")
    return 0


def run_info(args: argparse.Namespace) -> int:
    from collections import Counter

    from deixis.default_data import open_dataset

    ds = open_dataset(args.dataset)
    kind = "SYNTHETIC" if ds.synthetic else "recorded"
    print(f"{ds.root}  ({kind}, {len(ds.take_names())} takes, {len(ds.movements())} movements)")
    tasks = Counter(ds.task(n) for n in ds.take_names())
    print("takes per task: " + ", ".join(f"{t} {c}" for t, c in tasks.items()))
    for name, sel in ds.selections.items():
        print(f"  {name:16s} {len(sel):4d} movements  phase {sel.phase:5s}  {sel.description}")
    return 0


def run_selections(args: argparse.Namespace) -> int:
    """Rebuilding selections rewrites the index, so it is a command of its own that the user asks for by name."""
    from deixis.dataset import Dataset
    from deixis.errors import DeixisError

    ds = Dataset.open(args.dataset)
    if not ds.movements():
        raise DeixisError(f"dataset {ds.root} has no movements yet; segment it first "
                          f"(`deixis analyze {ds.root} --write-back`)")
    ds.make_standard_selections(args.seed)
    ds.save()
    for name in ("train", "val", "test"):
        print(f"  {name:6s} {len(ds.selection(name)):4d} movements  {ds.selection(name).description}")
    print(f"selections written to {ds.root / 'dataset.json'}")
    return 0


def run_plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    from deixis.default_data import open_dataset
    from deixis.dataset.figure import plot_overview
    from deixis.fileio import check_figure_name
    from deixis.errors import DeixisError
    from deixis.fileio import check_writable_folder

    out = Path(args.out)
    check_figure_name(out)
    if out.is_dir():
        raise DeixisError(f"--out {out} is a folder; give an image file name")
    check_writable_folder(out.parent, f"--out {out}")
    print(f"wrote {plot_overview(open_dataset(args.dataset), out)}")
    return 0


def run_where(args: argparse.Namespace) -> int:
    from deixis.default_data import default_dataset_path

    print(default_dataset_path())
    return 0
