"""``deixis sweep POLICY --out DIR``: where a policy can point. A grid of targets all around the character
(azimuth every 15°, heights 0.5/1.3/2.2 m, distances 0.7/2/4 m: 216 targets), each rolled out from rest with the
hand on its side; writes ``sweep.json`` (every target's angle at its best moment under the policy's rule, and
whether it fell) and the polar heat map ``sweep.png``. Files in an existing --out folder are replaced, as
``deixis evaluate`` does."""

from __future__ import annotations

import argparse


def _floats(text: str, flag: str) -> list[float]:
    import math

    from deixis.errors import DeixisError

    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) for v in values):
        raise DeixisError(f"{flag} expects comma-separated finite numbers (metres), got {text[:80]!r}")
    return values


def register(sub: argparse._SubParsersAction) -> None:
    from deixis.evaluation.sweep import AZIMUTH_STEP_DEG, DISTANCES_M, HEIGHTS_M, RAY_CHUNK
    from deixis.parallel import add_ray_flag

    p = sub.add_parser("sweep", help="where a policy can point: a grid of targets all around (sweep.json, sweep.png)",
                       description=__doc__)
    p.add_argument("policy", metavar="POLICY", help="a policy file (policy.pt) or a bundled name")
    p.add_argument("--out", default="out/sweep", help="output folder (default: out/sweep)")
    p.add_argument("--azimuth-step", type=float, default=AZIMUTH_STEP_DEG, metavar="DEG",
                   help=f"azimuth step in degrees (default: {AZIMUTH_STEP_DEG:g})")
    p.add_argument("--heights", default=",".join(f"{v:g}" for v in HEIGHTS_M), metavar="H,...",
                   help="target heights in metres (default: %(default)s)")
    p.add_argument("--distances", default=",".join(f"{v:g}" for v in DISTANCES_M), metavar="D,...",
                   help="horizontal target distances in metres (default: %(default)s)")
    add_ray_flag(p, f"roll the grid out as Ray tasks of {RAY_CHUNK} targets each")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from deixis.errors import DeixisError
    import numpy as np

    from deixis.evaluation.sweep import STEP_M, WITHIN_AZIMUTH_DEG, WITHIN_DEG, sweep, write_sweep
    from deixis.fileio import check_writable_folder
    from deixis.limits import check_size
    from deixis.parallel import check_ray_flag
    from deixis.rl.policy import load_policy

    heights, distances = _floats(args.heights, "--heights"), _floats(args.distances, "--distances")
    if not 0 < args.azimuth_step <= 360:  # also refuses NaN
        raise DeixisError(f"--azimuth-step must be over 0 and at most 360 degrees, got {args.azimuth_step:g}")
    if min(distances) < 0.3 or max(distances) > 20 or min(heights) < 0 or max(heights) > 5:
        raise DeixisError("--distances must lie in 0.3..20 m and --heights in 0..5 m")
    check_size("targets", max(1, round(360.0 / args.azimuth_step)) * len(heights) * len(distances),
               "--azimuth-step x --heights x --distances")
    out = Path(args.out)
    check_writable_folder(out, f"--out {args.out}")
    check_ray_flag(args.ray, "sweep without --ray")
    policy = load_policy(args.policy)
    result = sweep(policy, args.azimuth_step, heights, distances, progress=print, ray_address=args.ray)
    grid = {"azimuth_step_deg": args.azimuth_step, "heights_m": heights, "distances_m": distances}
    paths = write_sweep(result, out, grid)
    print(f"{result.policy}: {result.within:.1%} of the grid targets with |azimuth| <= {WITHIN_AZIMUTH_DEG:g}° "
          f"within {WITHIN_DEG:g}° ({len(result.targets)} targets, {sum(r['fell'] for r in result.targets)} fell); "
          f"all azimuths: {result.within_all:.1%}")
    split = result.within_by_support()
    if split is not None:
        lo, hi = result.recorded_elevations_deg
        share = {k: "-" if v["fraction"] is None else f"{v['fraction']:.1%}" for k, v in split.items()}
        print(f"  within the recorded targets' elevations ({lo:.0f}° to {hi:.0f}° from the eye): {share['inside']} "
              f"of {split['inside']['n']}; above or below them: {share['outside']} of {split['outside']['n']}")
    stepped = [r for r in result.targets if r["foot_travel_m"] > STEP_M]
    print(f"  feet: {len(stepped)} of {len(result.targets)} episodes moved a foot over {STEP_M * 100:g} cm; "
          f"pelvis turn median {np.median([abs(r['turn_deg']) for r in result.targets]):.0f}°, "
          f"largest {max(abs(r['turn_deg']) for r in result.targets):.0f}°")
    for kind, path in paths.items():
        print(f"{kind:>7}: {path}")
    return 0
