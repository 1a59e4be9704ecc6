"""``deixis generate --target X Y Z --out FILE`` (or ``--targets targets.csv --out DIR``): motion files of the
character pointing, from a policy: BVH (the deixis skeleton, for Blender), DeepMimic ``.txt``, or deixis ``.npz``
with the target, the movement's phases and the pointing-angle curve. ``--apex-at T`` holds the rest pose first
so that the stroke's apex lands at T seconds (e.g. on the word "that" of an utterance); ``--hold S`` makes a
whole gesture (hold, then retract) and ``--rise S`` asks a policy told its tempo for a stroke of S seconds."""

from __future__ import annotations

import argparse

from deixis.commands import POLICY_HELP

CSV_HELP = ("CSV with columns name,x,y,z[,hand][,apex_at][,hold][,rise] (metres, seconds; one file NAME.<format> per "
            "row in --out DIR)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("generate", help="motion files (BVH, DeepMimic, npz) of a policy pointing, the apex timed "
                                        "with --apex-at", description=__doc__)
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--target", nargs=3, type=float, metavar=("X", "Y", "Z"),
                       help="target in metres in the character's frame (x forward, y left, z up from the floor)")
    which.add_argument("--targets", metavar="CSV", help=CSV_HELP)
    p.add_argument("--out", required=True,
                   help="the file to write (.npz, .bvh or .txt) with --target; a folder with --targets")
    p.add_argument("--format", choices=("npz", "bvh", "txt"), default=None,
                   help="file format with --targets (default: npz); with --target the extension of --out decides")
    p.add_argument("--hand", choices=("right", "left"), default=None, help="pointing hand (default: the target's side)")
    p.add_argument("--policy", default=None, help=POLICY_HELP)
    p.add_argument("--duration", type=float, default=None,
                   help="seconds simulated from the target's onset, over 0.2 and at most 60 (default: 2.4); "
                        "the rest before the apex comes on top")
    p.add_argument("--apex-at", type=float, default=None, metavar="T",
                   help="hold the rest pose first so that the stroke's apex lands at T seconds in the file "
                        "(with --targets: for rows without apex_at)")
    p.add_argument("--hold", type=float, default=None, metavar="S",
                   help="a whole gesture: hold S seconds after the apex, then the target is withdrawn and the "
                        "character retracts; the file ends at rest (policies trained to retract only; a targets "
                        "CSV may give a hold column)")
    p.add_argument("--rise", type=float, default=None, metavar="S",
                   help="a tempo request: the stroke takes S seconds from rest to the apex, within the rises the "
                        "policy trained on (policies told their tempo only; default for them 0.75; a targets CSV "
                        "may give a rise column)")
    p.add_argument("--fps", type=float, default=None,
                   help="frame rate of the file (default: the control rate, 30; e.g. 60 or 120)")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    import numpy as np

    from deixis.commands.convert import FPS_RANGE
    from deixis.errors import DeixisError
    from deixis.evaluation.protocol import CONTROL_HZ
    from deixis.evaluation.single import default_hand, parse_duration, parse_target
    from deixis.fileio import check_output_file, check_writable_folder, claim_new
    from deixis.outputs.gestures import (HOLD_MAX_S, FORMATS, RISE_MAX_S, Request, generate, read_targets_csv,
                                         write_all)
    from deixis.limits import check_size
    from deixis.rl.policy import default_policy_name, load_policy

    # Every input and output is checked before the policy runs, so that a bad one writes nothing.
    duration = parse_duration(args.duration)
    fps = CONTROL_HZ if args.fps is None else float(args.fps)
    if not FPS_RANGE[0] <= fps <= FPS_RANGE[1]:
        raise DeixisError(f"--fps must be between {FPS_RANGE[0]:g} and {FPS_RANGE[1]:g} frames per second, got {fps:g}")
    if args.apex_at is not None and not 0 < args.apex_at <= 600:
        raise DeixisError(f"--apex-at must be over 0 and at most 600 s, got {args.apex_at:g}")
    if args.hold is not None and not 0 <= args.hold <= HOLD_MAX_S:
        raise DeixisError(f"--hold must be between 0 and {HOLD_MAX_S:g} s, got {args.hold:g}")
    if args.rise is not None and not 0 < args.rise <= RISE_MAX_S:
        raise DeixisError(f"--rise must be over 0 and at most {RISE_MAX_S:g} s, got {args.rise:g}")
    out = Path(args.out)
    if args.target is not None:
        if args.format is not None:
            raise DeixisError("--format applies to --targets; with --target the extension of --out decides")
        if out.suffix.lower() not in FORMATS.values():
            raise DeixisError(f"--out {out}: give a file name ending in {', '.join(FORMATS.values())}")
        target = parse_target(args.target)
        requests = [Request(out.stem, target, args.hand or default_hand(target), args.apex_at, hold=args.hold,
                            rise=args.rise)]
        check_output_file(out, force=args.force, flag="--out")
        paths = [out]
    else:
        if args.hand is not None:
            raise DeixisError("--hand applies to --target; give a hand column in the CSV for --targets")
        if out.exists() and not out.is_dir():
            raise DeixisError(f"--out {out} is a file; with --targets give a folder")
        requests = read_targets_csv(args.targets, args.apex_at, args.hold, args.rise)
        ext = FORMATS[args.format or "npz"]
        paths = [out / f"{r.name}{ext}" for r in requests]
        check_writable_folder(out, f"--out {out}")
        existing = [p for p in paths if p.exists()]
        if existing and not args.force:
            raise DeixisError(f"--out {out}: {len(existing)} of the files exist ({', '.join(p.name for p in existing[:3])}"
                              f"{', ...' if len(existing) > 3 else ''}); choose another folder or pass --force")
        folders = [p for p in paths if p.is_dir()]
        if folders:
            raise DeixisError(f"--out {out}: {folders[0].name} is a folder; rename it or the row")
    # Every motion is held until all are written: their frames together are bounded.
    check_size("frames", sum(((r.apex_at or 0.0) + duration) * fps for r in requests),
               "--apex-at/apex_at + --duration at --fps" + (" over the CSV's rows" if len(requests) > 1 else ""))
    if args.targets is not None:
        claim_new([p for p in paths if not p.exists()])
    policy = load_policy(args.policy or default_policy_name())
    progress = args.targets is not None and sys.stderr.isatty()
    results = generate(policy, requests, duration, fps, progress=progress)
    write_all(results, paths, progress=progress)
    for result, path in zip(results, paths):
        clip, req = result.clip, result.request
        line = (f"{path}: {clip.n_frames} frames at {clip.fps:g} fps ({clip.duration:.2f} s), {policy.name}, "
                f"{req.hand} hand, target ({', '.join(f'{v:.2f}' for v in req.target)}) m")
        if result.apex_s is None:
            line += "; no apex found in the motion (no phases annotated)"
        elif req.apex_at is None:
            line += f"; apex at {result.apex_s:.3f} s"
            if result.clip.meta.get("rise_asked_s") is not None:
                line += f" (rise asked {result.clip.meta['rise_asked_s']:.2f} s)"
        else:
            line += (f"; apex at {result.apex_s:.3f} s (asked {req.apex_at:.3f} s, error {result.apex_error_s:+.3f} s; "
                     f"{result.rest_s:.2f} s of rest, then the policy's {result.rise_time_s:.2f} s rise)")
        if req.hold is not None and result.clip.meta.get("withdrawn_s") is not None:
            line += f"; withdrawn at {result.clip.meta['withdrawn_s']:.3f} s"
        for note in result.notes:
            if note != "the character fell" and "no pointing movement" not in note:
                line += f"; {note}"
        if result.fell:
            line += "; the character fell"
        print(line)
    if len(results) > 1:
        errors = np.array([abs(r.apex_error_s) for r in results if r.apex_error_s is not None])
        if len(errors):
            print(f"wrote {len(results)} files to {out}; apex error: median {np.median(errors):.3f} s, "
                  f"max {errors.max():.3f} s, within 0.1 s: {np.mean(errors <= 0.1):.0%}")
        else:
            print(f"wrote {len(results)} files to {out}")
    return 0
