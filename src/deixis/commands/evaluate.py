"""``deixis evaluate POLICY...``: the held-out protocol (paper Tables III-IV, Fig. 5) for trained policies;
with ``--referential`` also referential accuracy among distractors (Table V, ``referential.png``)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    from deixis.evaluation.protocol import DEFAULT_HORIZON, HORIZONS
    from deixis.evaluation.referential import DEFAULT_TARGETS
    from deixis.observer import DEFAULT_VIEWPOINT, VIEWPOINTS

    p = sub.add_parser("evaluate", help="evaluate policies on held-out targets (Tables III-IV, Fig. 5)",
                       description=__doc__)
    p.add_argument("policies", nargs="+", metavar="POLICY",
                   help="policy files (policy.pt from `deixis train`) or bundled names (see `deixis evaluate --list`)")
    p.add_argument("--dataset", default=None, help="dataset folder (default: the default synthetic dataset)")
    p.add_argument("--selection", "--split", dest="selection", default="test",
                   help="selection of held-out movements (default: test; test360 spans every quadrant and is also "
                        "reported per quadrant)")
    p.add_argument("--out", default="out/evaluation", help="output folder (default: out/evaluation)")
    p.add_argument("--horizon", choices=HORIZONS, default=DEFAULT_HORIZON,
                   help="episode end: the recorded movement's reward peak (as in the paper's Fig. 5) or its full "
                        f"duration (default: {DEFAULT_HORIZON})")
    p.add_argument("--allow-train-targets", action="store_true",
                   help="evaluate even on targets a policy was trained on (the numbers are then not held-out)")
    p.add_argument("--referential", action="store_true",
                   help="also measure referential accuracy: observers pick the target among 4 distractors at "
                        "5/10/20/40 degrees (referential.json, referential.md = Table V, referential.png)")
    p.add_argument("--referential-targets", type=int, default=None, metavar="N",
                   help=f"targets for --referential: the held-out ones, then front-region targets up to N "
                        f"(default: {DEFAULT_TARGETS})")
    p.add_argument("--viewpoint", choices=tuple(VIEWPOINTS), default=None,
                   help=f"the observers' viewpoint for --referential (default: {DEFAULT_VIEWPOINT})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from deixis.default_data import open_dataset
    from deixis.errors import DeixisError
    from deixis.evaluation.referential import DEFAULT_TARGETS, evaluate_referential
    from deixis.evaluation.runner import evaluate, row_names
    from deixis.fileio import check_writable_folder, staged_files, write_text_atomic
    from deixis.limits import check_size
    from deixis.observer import DEFAULT_VIEWPOINT
    from deixis.rl.policy import load_policy

    if not args.referential and (args.referential_targets is not None or args.viewpoint is not None):
        raise DeixisError("--referential-targets and --viewpoint belong to --referential; add --referential")
    n_targets = DEFAULT_TARGETS if args.referential_targets is None else args.referential_targets
    if args.referential and n_targets < 1:
        raise DeixisError(f"--referential-targets must be at least 1, got {n_targets}")
    if args.referential:
        check_size("targets", n_targets, "--referential-targets")
    check_writable_folder(Path(args.out), f"--out {args.out}")  # before the (long) evaluation
    ds = open_dataset(args.dataset)
    policies = [load_policy(p) for p in args.policies]
    out = Path(args.out)
    with staged_files(out) as stage:  # the tables, figures and JSON of one run replace an earlier run's together
        result = evaluate(policies, ds, stage, horizon=args.horizon, selection=args.selection,
                          allow_train_targets=args.allow_train_targets, progress=print)
        if args.referential:
            paths = evaluate_referential(policies, row_names(policies), result.episodes, stage, n_targets,
                                         args.viewpoint or DEFAULT_VIEWPOINT, synthetic=ds.synthetic, progress=print)
            markdown = result.paths["markdown"]
            write_text_atomic(markdown, markdown.read_text() + "\nTable V (referential accuracy among distractors): "
                              "see [referential.md](referential.md), figure referential.png.\n")
            result.paths.update(paths)
    result.paths = {kind: out / Path(path).relative_to(stage) for kind, path in result.paths.items()}
    print(result.paths["markdown"].read_text())
    if args.referential:
        print(result.paths["referential_md"].read_text())
    for kind, path in result.paths.items():
        print(f"{kind:>9}: {path}")
    return 0
