"""``deixis view [POLICY]``: watch a policy point live in MuJoCo's window and pick targets from the keyboard,
or ``deixis view --clip FILE`` to play a recording (npz, BVH, DeepMimic txt) on the humanoid in a loop."""

from __future__ import annotations

import argparse

from deixis.commands import POLICY_HELP


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("view", help="interactive viewer: a policy points live at targets you pick, or a clip plays",
                       description=__doc__ + " Keys: Up/Down next/previous held-out target, Enter random "
                                              "target, Left/Right that hand, Space pause, Backspace restart.")
    p.add_argument("policy", nargs="?", default=None, help=POLICY_HELP)
    p.add_argument("--target", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                   help="first target in metres (x forward, y left, z up); Up/Down then step through the held-out ones")
    p.add_argument("--hand", choices=("right", "left"), default=None, help="hand for --target (default: its side)")
    p.add_argument("--clip", default=None, help="play this motion file instead of running a policy")
    p.add_argument("--dataset", default=None, help="dataset whose held-out targets Up/Down step through (default: the default set)")
    p.add_argument("--seconds", type=float, default=None, metavar="S",
                   help="close the window by itself after S seconds (demos, scripted checks)")
    p.add_argument("--report", default=None, metavar="FILE",
                   help="write a JSON summary when the window closes: frames shown, frames per second, the "
                        "real-time factor (motion seconds per wall second), and the status line, reward and "
                        "fingertip-target distance on the first and the last frame")
    p.add_argument("--force", action="store_true", help="replace --report if it exists")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from deixis.errors import DeixisError
    from deixis.outputs.live import ClipPlayback, Goal, LiveSession
    from deixis.outputs.viewer import check_display, run_window

    check_display()  # before loading anything: fail fast on a headless machine
    if args.seconds is not None and not args.seconds > 0:
        raise DeixisError(f"--seconds {args.seconds}: give a positive number of seconds")
    if args.report is not None:
        from deixis.fileio import check_output_file

        check_output_file(args.report, force=args.force, flag="--report")
    if args.clip is not None:
        if args.policy or args.target:
            raise DeixisError("--clip plays a recording: give it without a policy or --target")
        from deixis.motion import io
        from deixis.motion.clip import MotionClip

        clip = io.load(args.clip)
        if not isinstance(clip, MotionClip):
            raise DeixisError(f"{args.clip}: a marker take has no skeleton to show; import it into a dataset first "
                              "(deixis data import) or convert a retargeted BVH")
        session = ClipPlayback(clip, Path(args.clip).name)
    else:
        from deixis.default_data import open_dataset
        from deixis.evaluation.protocol import heldout_episodes
        from deixis.evaluation.single import default_hand, parse_target
        from deixis.rl.policy import default_policy_name, load_policy

        policy = load_policy(args.policy or default_policy_name())
        goals = [Goal(ep.target, ep.hand, f"held-out {ep.label}") for ep in heldout_episodes(open_dataset(args.dataset))]
        if args.target is not None:
            target = parse_target(args.target)
            goals.insert(0, Goal(target, args.hand or default_hand(target), "your target"))
        session = LiveSession(policy, goals)
    try:
        summary = run_window(session, seconds=args.seconds)
    finally:
        session.close()
    if args.report is not None:
        import json

        from deixis.fileio import write_text_atomic

        write_text_atomic(args.report, json.dumps(summary, indent=1) + "\n")
    return 0
