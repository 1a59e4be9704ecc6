"""``deixis serve [POLICY] [--port N]``: the browser viewer. A policy points live, in a web page, at a target you
drag with a gizmo; pick the hand and the policy in the page. Needs viser (pip install 'deixis[serve]')."""

from __future__ import annotations

import argparse

from deixis.commands import POLICY_HELP


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="browser viewer: a policy points live at a target you drag in a web page",
                       description=__doc__)
    p.add_argument("policy", nargs="?", default=None, help=POLICY_HELP)
    p.add_argument("--port", default="8080", metavar="N", help="TCP port to serve on, 1-65535 (default: 8080)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default: 127.0.0.1, this machine only; 0.0.0.0 shows it to your network)")
    p.add_argument("--target", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                   help="first target in metres (x forward, y left, z up; default: 2.0 -0.9 1.45)")
    p.add_argument("--hand", choices=("auto", "right", "left"), default="auto",
                   help="pointing hand (default: auto, the hand on the target's side)")
    p.add_argument("--ghost", action="store_true", help="start with the nearest recorded movement shown as a ghost")
    p.add_argument("--seconds", type=float, default=None, metavar="S",
                   help="stop by itself after S seconds and print how well it kept real time (scripted runs)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import math
    import time

    from deixis.errors import DeixisError
    from deixis.outputs.serve import DEFAULT_TARGET, BrowserViewer, check_port_free, parse_port, require_viser

    started = time.perf_counter()
    port = parse_port(args.port)  # all the cheap checks first: one line before anything heavy is loaded
    if args.seconds is not None and not (math.isfinite(args.seconds) and args.seconds > 0):
        raise DeixisError(f"--seconds {args.seconds}: give a positive number of seconds")
    require_viser()
    check_port_free(args.host, port)
    from deixis.evaluation.single import parse_target
    from deixis.rl.policy import default_policy_name

    target = DEFAULT_TARGET if args.target is None else parse_target(args.target)
    viewer = BrowserViewer(args.policy or default_policy_name(), host=args.host, port=port, target=target,
                           hand=args.hand, ghost=args.ghost)
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():  # `kill` stops it as Ctrl+C does: port let go
        signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        url = viewer.start()
        print(f"deixis serve: {viewer.policy_name} at {url} (ready in {time.perf_counter() - started:.1f} s; "
              + ("Ctrl+C stops)" if args.seconds is None else f"stops after {args.seconds:g} s)"), flush=True)
        deadline = math.inf if args.seconds is None else time.perf_counter() + args.seconds
        try:
            while time.perf_counter() < deadline:
                time.sleep(min(0.2, max(0.0, deadline - time.perf_counter())))
        except KeyboardInterrupt:  # Ctrl+C is how it is stopped: not an error
            pass
    finally:
        stats = viewer.stats()
        viewer.stop()
    print(f"deixis serve: {stats['steps']} control steps in {stats['seconds']:.1f} s: {stats['steps_per_s']:.1f} "
          f"steps/s, real-time factor {stats['realtime_factor']:.2f}, {100 * stats['core_share']:.0f}% of one core "
          f"simulating, {stats['late_steps']} late", flush=True)
    return 0
