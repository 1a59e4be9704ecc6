"""``deixis demo`` (the README's main command, ``make demo``): the whole pipeline on the embedded defaults --
the synthetic dataset, its analysis (Tables I-II, Figures 1-3), the evaluation of the bundled policies on the
held-out targets (Tables III-IV, Figure 5), and videos of the default policy pointing in front of the
character and behind it."""

from __future__ import annotations

import argparse
from pathlib import Path

# A held-out-like target in front of the character, to the right, at shoulder height.
VIDEO_TARGET = (2.0, -0.9, 1.45)
# A target behind the character, on its right, below shoulder height: only a policy that points anywhere
# (deixis.rl.policy.DEFAULT_POLICY) turns to it; the others show how far round they get.
BACK_TARGET = (-1.5, -1.0, 1.2)
#: The videos, in order: (file name stem, target, where the target is). Each writes STEM.mp4 and STEM_strip.png.
VIDEOS = (("pointing", VIDEO_TARGET, "in front"), ("pointing_back", BACK_TARGET, "behind"))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the whole pipeline on the embedded defaults", description=__doc__)
    p.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    p.add_argument("--dataset", default=None, help="dataset folder (default: the default synthetic dataset)")
    p.add_argument("--no-video", action="store_true", help="skip the videos (no OpenGL needed)")
    p.set_defaults(func=run)


def _stage(i: int, n: int, text: str) -> None:
    print(f"\n[{i}/{n}] {text}", flush=True)


def write_videos(policy, out: Path, first_stage: int = 1, stages: int = len(VIDEOS), size=(640, 480),
                 duration: float | None = None) -> list[tuple[str, Path]]:
    """The ``VIDEOS`` of ``policy`` (its own pointing rule's ray drawn) and their strips in ``out``, one stage
    each from ``first_stage``; returns what was written, as ``(kind, path)``."""
    import numpy as np

    from deixis.evaluation.single import DEFAULT_DURATION_S, default_hand, point
    from deixis.pointing import angle_label
    from deixis.outputs.render import MotionRenderer, write_strip, write_video

    written = []
    with MotionRenderer(*size) as renderer:
        for i, (stem, where, place) in enumerate(VIDEOS):
            target = np.array(where, float)
            hand = default_hand(target)
            _stage(first_stage + i, stages, f"video: {policy.name} pointing at {where}, {place}, with the {hand} hand")
            single, roll = point(policy, target, hand, DEFAULT_DURATION_S if duration is None else duration)
            images = renderer.frames(roll.qpos[0], target=target, ray_hand=hand, rule=single.pointing_rule)
            video = write_video(images, out / f"{stem}.mp4", fps=1.0 / roll.dt)
            strip = write_strip(images, out / f"{stem}_strip.png")
            print(f"  r_max {single.r_max:.3f}, best {angle_label(single.pointing_rule)} "
                  f"{single.angle_deg_at_best:.1f} deg")
            written += [("video", video), ("strip", strip)]
    return written


def run(args: argparse.Namespace) -> int:
    from deixis.analysis import tables as tb
    from deixis.analysis.report import analyze_dataset, write_report
    from deixis.default_data import default_dataset_path, open_dataset
    from deixis.errors import DeixisError
    from deixis.evaluation.runner import evaluate
    from deixis.fileio import check_writable_folder
    from deixis.rl.policy import bundled_policies, default_policy_name, load_policy

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise DeixisError(f"--out {out} is a file; give a folder")
    check_writable_folder(out, f"--out {out}")
    stages = 4 if args.no_video else 4 + len(VIDEOS)
    written: list[tuple[str, Path]] = []

    _stage(1, stages, f"dataset: {args.dataset or default_dataset_path()} (synthetic unless you pass --dataset)")
    ds = open_dataset(args.dataset)
    print(f"  {len(ds.take_names())} takes, {len(ds.movements())} movements, synthetic={ds.synthetic}")
    written.append(("dataset", ds.root))

    _stage(2, stages, "analysis: segmentation, Tables I-II, Figures 1-3")
    analysis = analyze_dataset(ds)
    data = write_report(analysis, out / "analysis")
    print(tb.table1_markdown(data))
    print(tb.table2_markdown(data))
    written.append(("analysis", out / "analysis"))

    names = bundled_policies()
    if not names:
        raise DeixisError("no bundled policies are installed: reinstall deixis, or train one with `deixis train dm32`")
    _stage(3, stages, f"evaluation of the bundled policies ({', '.join(names)}) on the held-out targets")
    policies = [load_policy(name) for name in names]
    result = evaluate(policies, ds, out / "evaluation", progress=lambda msg: print(f"  {msg}", flush=True))
    written.append(("evaluation", out / "evaluation"))

    _stage(4, stages, "Tables III-IV (ours beside the paper's)")
    print(result.paths["markdown"].read_text())

    if not args.no_video:
        policy = policies[names.index(default_policy_name())]
        written += write_videos(policy, out, first_stage=5, stages=stages)

    print("\nwritten:")
    for kind, path in written:
        print(f"  {kind:>10}: {path}")
    return 0
