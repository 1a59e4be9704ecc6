"""``deixis render [POLICY] --target X Y Z --out video.mp4``: a video of a policy pointing at a target, with
the target as a red sphere, the pointing ray under the policy's own rule (the forearm's, or the eye-fingertip
line's), and optionally the nearest recorded movement as a ghost."""

from __future__ import annotations

import argparse

from deixis.commands import POLICY_HELP


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render a policy pointing at a target to MP4/GIF (and a PNG strip)",
                       description=__doc__)
    p.add_argument("policy", nargs="?", default=None, help=POLICY_HELP)
    p.add_argument("--target", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="target in metres in the character's frame (x forward, y left, z up)")
    p.add_argument("--out", default="out/pointing.mp4", help="video file, .mp4 or .gif (default: out/pointing.mp4)")
    p.add_argument("--hand", choices=("right", "left"), default=None, help="pointing hand (default: the target's side)")
    p.add_argument("--duration", type=float, default=None,
                   help="seconds to simulate, over 0.2 and at most 60 (default: 2.4)")
    p.add_argument("--ghost", action="store_true",
                   help="show the recorded movement with the nearest target (same hand) as a translucent ghost")
    p.add_argument("--ghost-offset", type=float, default=0.9,
                   help="sideways distance of the ghost from the character in metres (default: 0.9; 0 overlays it)")
    p.add_argument("--dataset", default=None, help="dataset for --ghost (default: the default dataset)")
    p.add_argument("--strip", default=None, help="also write a strip of 6 frames to this image (.png, .jpg or .jpeg)")
    p.add_argument("--size", nargs=2, type=int, default=(640, 480), metavar=("W", "H"),
                   help="image size in pixels (16 to 4096 each)")
    p.add_argument("--force", action="store_true", help="replace --out (and --strip) if they exist")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from deixis.errors import DeixisError
    from pathlib import Path

    from deixis.evaluation.single import default_hand, nearest_recorded_movement, parse_duration, parse_target, point
    from deixis.evaluation.protocol import control_steps
    from deixis.fileio import atomic_paths, check_output_file
    from deixis.limits import check_size
    from deixis.outputs.render import IMAGE_SUFFIXES, VIDEO_SUFFIXES, MotionRenderer, write_strip, write_video
    from deixis.pointing import angle_label
    from deixis.rl.policy import default_policy_name, load_policy

    # Every output is checked before the (slow) rendering, so a bad one never leaves the others half made.
    if not args.out.lower().endswith(VIDEO_SUFFIXES):
        raise DeixisError(f"--out {args.out}: use a .mp4 or .gif file name")
    if args.strip is not None and not args.strip.lower().endswith(IMAGE_SUFFIXES):
        raise DeixisError(f"--strip {args.strip}: use a {', '.join(IMAGE_SUFFIXES)} file name")
    if args.strip is not None and Path(args.strip).resolve() == Path(args.out).resolve():
        raise DeixisError(f"--strip {args.strip} is the --out file; give them different names")
    if not all(16 <= v <= 4096 for v in args.size):
        raise DeixisError(f"--size must be two whole numbers of pixels from 16 to 4096, got {args.size[0]} {args.size[1]}")
    target = parse_target(args.target)
    hand = args.hand or default_hand(target)
    duration = parse_duration(args.duration)
    check_size("video pixels", control_steps(duration) * args.size[0] * args.size[1], "--duration x --size")
    check_output_file(args.out, force=args.force, flag="--out")
    if args.strip is not None:
        check_output_file(args.strip, force=args.force, flag="--strip")
    policy = load_policy(args.policy or default_policy_name())
    result, roll = point(policy, target, hand, duration)
    qpos = roll.qpos[0]
    ghost = None
    if args.ghost:
        clip = nearest_recorded_movement(target, hand, args.dataset)
        if clip is None:
            raise DeixisError(f"--ghost: the dataset has no single-target movement with the {hand} hand")
        ghost = clip.resample(1.0 / roll.dt).qpos()
    width, height = args.size
    with MotionRenderer(width, height) as renderer:
        images = renderer.frames(qpos, target=target, ghost_seq=ghost, ghost_offset=(0.0, args.ghost_offset, 0.0),
                                 ray_hand=hand, rule=result.pointing_rule)
    outputs = [args.out] + ([args.strip] if args.strip else [])
    with atomic_paths(outputs) as tmps:  # the video and its strip are moved in together, or neither
        write_video(images, tmps[0], fps=1.0 / roll.dt)
        if args.strip:
            write_strip(images, tmps[1])
    print(f"{args.out}: {len(images)} frames of {policy.name}; r_max {result.r_max:.3f}, "
          f"{angle_label(result.pointing_rule)} there {result.angle_deg_at_best:.1f} deg"
          + (f"; strip {args.strip}" if args.strip else ""))
    return 0
