"""``deixis point --target X Y Z``: run a bundled (or given) policy toward one target and print its precision,
measured under the policy's own pointing rule (forearm, or eye-fingertip). A policy that observes distractors
(``context``) points among the ``--distractor`` objects, or 4 placed 10 degrees from the target, and the
output adds how an observer facing it reads the gesture."""

from __future__ import annotations

import argparse

from deixis.commands import POLICY_HELP


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("point", help="point at one target with a trained policy and print the precision",
                       description=__doc__)
    p.add_argument("--target", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="target in metres in the character's frame (x forward, y left, z up from the floor)")
    p.add_argument("--hand", choices=("right", "left"), default=None, help="pointing hand (default: the target's side)")
    p.add_argument("--policy", default=None, help=POLICY_HELP)
    p.add_argument("--duration", type=float, default=None,
                   help="episode length in seconds, over 0.2 and at most 60 (default: 2.4)")
    p.add_argument("--distractor", nargs=3, type=float, action="append", metavar=("X", "Y", "Z"),
                   help="another object near the target (repeat for more; policies trained with distractors "
                        "only; default for them: 4 at 10 degrees from the target)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from deixis.evaluation.single import default_hand, parse_distractors, parse_duration, parse_target, point
    from deixis.pointing import RULE_RAYS, angle_label, rule_label
    from deixis.rl.policy import default_policy_name, load_policy
    from deixis.sim.config import recorded

    target = parse_target(args.target)
    duration = parse_duration(args.duration)
    policy = load_policy(args.policy or default_policy_name())
    hand = args.hand or default_hand(target)
    distractors = parse_distractors(args.distractor, policy, target, hand)
    result, _ = point(policy, target, hand, duration, distractors)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(f"policy {result.policy}, {result.hand} hand, target ({', '.join(f'{v:.2f}' for v in result.target)}) m")
        rule = result.pointing_rule
        variant = recorded(policy.sim_config).get("pointing_variant", "paper")
        top = "0.632" if variant == "paper" else "1"
        print(f"  pointing rule: {rule_label(rule)} (the ray {RULE_RAYS[rule]})")
        print(f"  best pointing reward r_max = {result.r_max:.3f} "
              f"({variant} variant; {top} = the ray exactly on target)")
        print(f"  {angle_label(rule)} there = {result.angle_deg_at_best:.1f} deg at t = {result.time_of_best_s:.2f} s")
        print(f"  fell: {'yes' if result.fell else 'no'}")
        if result.distractors is not None:
            given = "given" if args.distractor else "4 placed 10 deg from the target, seed 0"
            print(f"  among {len(result.distractors)} distractors ({given}): an observer facing the character "
                  f"(bayes) {'picks the target' if result.observer_picks_target else 'picks a distractor'}, "
                  f"legibility {result.legibility:.2f} at the apex")
    return 0
