"""Whether one recipe beats another over their seeds: reads the per-seed held-out numbers that
``benchmarks/seed_spread.py`` recorded (``benchmarks/results/seed_spread.json``) and prints, per metric, each
recipe's mean ± sd, the difference of the means (new - old) with Welch's 95% interval
(``evaluation.protocol.seed_difference``), and what the seeds show: "better" or "worse" where the interval
lies wholly on one side of zero, "not shown" where it straddles zero. The bundling rule (docs/design.md D63)
reads this verdict, so a gain is claimed only where the seeds show it. Writes the comparison to ``--out``.

    .venv/bin/python benchmarks/compare_recipes.py NEW OLD [--spread FILE] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPREAD = ROOT / "benchmarks/results/seed_spread.json"
#: +1: higher is better; -1: lower is better; 0: no better side (the paper's jerk is compared with people's).
DIRECTION = {"r_max": 1, "r_mean": 1, "imitation_error_m": -1, "fall_rate": -1, "angle_median_deg": -1,
             "angle_p90_deg": -1, "jerk_r": 0}


def verdict(ci95: list[float], direction: int) -> str:
    """What the seeds show about a difference (new - old) whose 95% interval is ``ci95``."""
    low, high = ci95
    if low <= 0.0 <= high:
        return "not shown"
    if direction == 0:
        return "higher" if low > 0 else "lower"
    return "better" if (low > 0) == (direction > 0) else "worse"


def compare(new: dict, old: dict) -> dict[str, dict]:
    """Per metric that both records hold on every seed: both sides' values, the difference and its verdict."""
    from deixis.evaluation.protocol import seed_difference

    out = {}
    for metric, direction in DIRECTION.items():
        a = [seed[metric] for seed in new["seeds"] if metric in seed]
        b = [seed[metric] for seed in old["seeds"] if metric in seed]
        if len(a) < len(new["seeds"]) or len(b) < len(old["seeds"]):
            continue
        diff = seed_difference(a, b)
        out[metric] = {"new": a, "old": b, **diff, "verdict": verdict(diff["ci95"], direction)}
    return out


def main() -> int:
    import numpy as np

    from deixis.errors import DeixisError
    from deixis.fileio import write_text_atomic

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("new", help="the recipe that would replace OLD (a name in --spread)")
    parser.add_argument("old")
    parser.add_argument("--spread", default=str(SPREAD), help="seed_spread.py's record")
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/recipe_comparisons.json"))
    args = parser.parse_args()
    recipes = json.loads(Path(args.spread).read_text())["recipes"]
    missing = [name for name in (args.new, args.old) if name not in recipes]
    if missing:
        print(f"error: {', '.join(missing)} not in {args.spread} (it holds {', '.join(sorted(recipes))}); "
              "measure a recipe's seeds with benchmarks/seed_spread.py first", file=sys.stderr)
        return 2
    try:
        result = compare(recipes[args.new], recipes[args.old])
    except DeixisError as err:  # a record with one seed
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"| metric | `{args.new}` mean ± sd | `{args.old}` mean ± sd | difference [Welch CI95] | seeds show |")
    print("|---|---|---|---|---|")
    for metric, row in result.items():
        def cell(values):
            return f"{np.mean(values):.4g} ± {np.std(values, ddof=1):.2g} (n = {len(values)})"
        low, high = row["ci95"]
        print(f"| {metric} | {cell(row['new'])} | {cell(row['old'])} | {row['difference']:+.3g} "
              f"[{low:+.3g}, {high:+.3g}] | {row['verdict']} |")
    earlier = json.loads(Path(args.out).read_text()) if Path(args.out).is_file() else {}
    earlier[f"{args.new} vs {args.old}"] = result
    write_text_atomic(args.out, json.dumps(dict(sorted(earlier.items())), indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
