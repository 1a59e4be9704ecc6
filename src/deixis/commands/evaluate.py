"""``deixis evaluate POLICY...``: the held-out protocol (paper Tables III-IV, Fig. 5) for trained policies;
with ``--referential`` also referential accuracy among distractors (Table V, ``referential.png``); with
``--kinematics`` Table II's rows measured like the recordings (``kinematics.md``, ``kinematics.png``)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    from deixis.evaluation.protocol import DEFAULT_HORIZON, HORIZONS
    from deixis.evaluation.referential import DEFAULT_TARGETS
    from deixis.observer import DEFAULT_VIEWPOINT, VIEWPOINTS
    from deixis.parallel import add_ray_flag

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
    p.add_argument("--group-targets", type=int, default=None, metavar="N",
                   help="also measure precision per region on N seeded GENERATED targets per region (quadrants; "
                        "elevation bands and sides for a sphere split), with the apex posture: groups.json, groups.md")
    p.add_argument("--group-seed", type=int, default=None, metavar="S",
                   help="seed of --group-targets' targets (default: 0; another seed for a decision that must not "
                        "see the targets a candidate was chosen on)")
    p.add_argument("--viewpoint", choices=tuple(VIEWPOINTS), default=None,
                   help=f"the viewpoint of Table V's per-observer rows for --referential (default: "
                        f"{DEFAULT_VIEWPOINT}; the worst case reads from every viewpoint)")
    p.add_argument("--referential-seed", type=int, default=None, metavar="S",
                   help="seed of --referential's region targets and scenes (default: 0; another seed for a "
                        "decision that must not see the evaluation's, docs/design.md D35)")
    p.add_argument("--kinematics", action="store_true",
                   help="also measure Table II's rows like the recordings: rise time, peak and mean wrist speed, time "
                        "to peak, profile shape, hold, retraction (kinematics.md, kinematics.png, results.json's "
                        "<row>.kinematics)")
    add_ray_flag(p, "roll the policies out as Ray tasks, one per policy")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from deixis.default_data import open_dataset
    from deixis.errors import DeixisError
    from deixis.evaluation.groups import MAX_PER_GROUP
    from deixis.evaluation.referential import DEFAULT_TARGETS
    from deixis.evaluation.referential_report import evaluate_referential
    from deixis.evaluation.runner import evaluate, row_names
    from deixis.fileio import check_writable_folder, staged_files, write_text_atomic
    from deixis.limits import check_size
    from deixis.observer import DEFAULT_VIEWPOINT
    from deixis.parallel import check_ray_flag
    from deixis.rl.policy import load_policy

    if not args.referential and (args.referential_targets is not None or args.viewpoint is not None
                                 or args.referential_seed is not None):
        raise DeixisError("--referential-targets, --referential-seed and --viewpoint belong to --referential; "
                          "add --referential")
    if args.referential_seed is not None and args.referential_seed < 0:
        raise DeixisError(f"--referential-seed must be 0 or more, got {args.referential_seed}")
    n_targets = DEFAULT_TARGETS if args.referential_targets is None else args.referential_targets
    if args.referential and n_targets < 1:
        raise DeixisError(f"--referential-targets must be at least 1, got {n_targets}")
    if args.referential:
        check_size("targets", n_targets, "--referential-targets")
    if args.group_targets is not None and not 1 <= args.group_targets <= MAX_PER_GROUP:
        raise DeixisError(f"--group-targets must be between 1 and {MAX_PER_GROUP} per region, got {args.group_targets}")
    check_writable_folder(Path(args.out), f"--out {args.out}")  # before the (long) evaluation
    check_ray_flag(args.ray, "evaluate without --ray")
    ds = open_dataset(args.dataset)
    policies = [load_policy(p) for p in args.policies]
    out = Path(args.out)
    with staged_files(out) as stage:  # the tables, figures and JSON of one run replace an earlier run's together
        result = evaluate(policies, ds, stage, horizon=args.horizon, selection=args.selection,
                          allow_train_targets=args.allow_train_targets, progress=print, kinematics=args.kinematics,
                          ray_address=args.ray)
        if args.referential:
            paths = evaluate_referential(policies, row_names(policies), result.episodes, stage, n_targets,
                                         args.viewpoint or DEFAULT_VIEWPOINT, seed=args.referential_seed or 0,
                                         synthetic=ds.synthetic, progress=print, ray_address=args.ray)
            markdown = result.paths["markdown"]
            write_text_atomic(markdown, markdown.read_text() + "\nTable V (referential accuracy among distractors): "
                              "see [referential.md](referential.md), figure referential.png.\n")
            result.paths.update(paths)
        if args.group_targets is not None:
            result.paths.update(_write_groups(policies, ds, args.selection, args.group_targets, stage,
                                              ds.synthetic, args.ray, args.group_seed or 0))
    result.paths = {kind: out / Path(path).relative_to(stage) for kind, path in result.paths.items()}
    print(result.paths["markdown"].read_text())
    if "groups_md" in result.paths:
        print(result.paths["groups_md"].read_text())
    if args.referential:
        print(result.paths["referential_md"].read_text())
    if args.kinematics:
        print(result.paths["kinematics_md"].read_text())
    for kind, path in result.paths.items():
        print(f"{kind:>9}: {path}")
    return 0


def _write_groups(policies, ds, selection: str, per_group: int, out, synthetic: bool,
                  ray_address: str | None = None, seed: int = 0) -> dict:
    """Per-region precision on generated targets (``deixis.evaluation.groups``): groups.json and groups.md, a
    policy's rows named as in the other tables (two files of one experiment by their file names). The
    references' apex posture per region is read over every movement of dataset ``ds``: it describes how the
    references hold the trunk there, not a held-out score, and a split's 3 movements per region are too few."""
    import json
    from dataclasses import replace

    from deixis.evaluation.groups import grouping_for, groups_markdown, precision_by_group
    from deixis.evaluation.protocol import episodes_from_clips
    from deixis.evaluation.runner import row_names
    from deixis.fileio import write_text_atomic
    from deixis.parallel import each

    episodes = episodes_from_clips([ds.movement_clip(ref, phase="full") for ref in ds.movements()])

    grouping = grouping_for(selection)
    names = row_names(policies)
    print(f"precision per {grouping}: {per_group} generated targets per region (seed {seed}), {len(policies)} policies")
    results = each(lambda p: precision_by_group(p, grouping, per_group, seed=seed, references=episodes), policies,
                   ray_address, "precision per region of", names)
    results = [replace(r, policy=name) for r, name in zip(results, names)]
    data = {"format": "deixis-groups", "format_version": 2, "split": selection,
            "references": f"every movement of the dataset ({len(episodes)})",
            "results": {r.policy: r.to_dict() for r in results}}
    paths = {"groups": out / "groups.json", "groups_md": out / "groups.md"}
    write_text_atomic(paths["groups"], json.dumps(data, indent=1) + "\n")
    write_text_atomic(paths["groups_md"], groups_markdown(results, synthetic))
    return paths
