"""``deixis mirror POLICY --hand left --out P.pt``: a copy of a policy whose ``--hand`` episodes run as the mirror
image of the other hand's. The humanoid is left-right symmetric, so a policy that points better with one hand
can lend that skill to the other: the observation is reflected through the character's sagittal plane, the actor
acts for the other hand, and its action is reflected back (docs/design.md D57). ``--hand none`` writes a copy
that runs both hands as trained. Every command that takes a policy runs the copy so, the ONNX export included;
``deixis info P.pt`` names the mirrored hand."""

from __future__ import annotations

import argparse

from deixis.body import HANDS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mirror", help="a copy of a policy that runs one hand as the mirror image of the other",
                       description=__doc__)
    p.add_argument("policy", help="policy file or bundled name (e.g. anywhere-sphere)")
    p.add_argument("--hand", required=True, choices=[*HANDS, "none"],
                   help="the hand whose episodes are mirrored onto the other hand's skill (none: neither)")
    p.add_argument("--out", required=True, metavar="P.pt", help="the policy file to write")
    p.add_argument("--force", action="store_true", help="replace --out if it exists")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from deixis.fileio import check_output_file
    from deixis.rl.policy import write_mirrored_policy

    out = check_output_file(args.out, args.force, "--out")
    hand = None if args.hand == "none" else args.hand
    policy = write_mirrored_policy(args.policy, hand, out)
    what = (f"its {hand} hand runs as the mirror image of its {'left' if hand == 'right' else 'right'} hand"
            if hand else "both hands run as trained")
    print(f"wrote {out}: policy {policy.name!r}, {what}")
    return 0
