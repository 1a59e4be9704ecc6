"""Write the "bring your own recordings" example folder: VR-style pointing trials as Unity-style CSV (y up,
left-handed, metres, irregular ~90 Hz frame times; right arm, both shoulders and an HMD; each trial ends on
the hold) with their targets.csv in the same frame, plus one BVH take in Mixamo's rig convention.

    .venv/bin/python tools/make_vr_trials.py --out examples/vr [--trials 12] [--seed 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main() -> int:
    from deixis.motion.foreign_rig import convention_bvh
    from deixis.synth.vr_trials import make_trials, write_trials

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="examples/vr")
    p.add_argument("--trials", type=int, default=12)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    out = write_trials(make_trials(args.trials, seed=args.seed), args.out)
    convention_bvh(Path(out) / "mixamo_raise.bvh", "mixamo")
    print(f"wrote {args.trials} CSV trials, targets.csv and mixamo_raise.bvh to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
