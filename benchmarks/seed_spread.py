"""The spread over seeds of a recipe's held-out numbers: reads ``deixis evaluate`` result folders (one per seed, the
same command for each) and prints, per recipe, each metric's mean, sd and Student-t 95% interval over the
seeds (``evaluation.protocol.seed_stats``), and writes JSON: the whole record to ``--out``, and the spread of
each recipe to the package's ``policies/seed_spread.json``, which ``deixis info`` reads beside the bundled policy
(the first folder of a recipe is the bundled seed's evaluation). Recipes not named keep their earlier record in
both files.

    .venv/bin/python benchmarks/seed_spread.py dm4=EVAL_SEED0,EVAL_SEED1,EVAL_SEED2 [dm16=...] [--out FILE]
        [--how NAME="how the seeds were made"]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = ROOT / "src/deixis/policies/seed_spread.json"
METRICS = ("r_max", "r_mean", "jerk_r", "imitation_error_m", "fall_rate")
#: The angle at the best moment under each policy's rule over the split's movements (its median and p90), where
#: the evaluation reports it; this script's JSON only (deixis info prints METRICS).
ANGLE_METRICS = ("angle_median_deg", "angle_p90_deg")


def main() -> None:
    from deixis.evaluation.protocol import seed_stats
    from deixis.fileio import write_text_atomic
    from deixis.provenance import environment_record

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recipes", nargs="+", metavar="NAME=DIR,DIR,...")
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/seed_spread.json"))
    parser.add_argument("--bundled", default=str(BUNDLED), help="the package's copy that deixis info reads")
    parser.add_argument("--how", action="append", default=[], metavar="NAME=TEXT",
                        help="how recipe NAME's seeds were made, where not the whole recipe retrained per seed "
                             "(a warm-started stage: its seeds from the same start)")
    args = parser.parse_args()
    how = dict(item.partition("=")[::2] for item in args.how)
    out = {}
    shown = METRICS + ANGLE_METRICS
    print("| recipe | seeds | " + " | ".join(f"{m}: mean ± sd [CI95]" for m in shown) + " |")
    print("|---|---|" + "---|" * len(shown))
    for item in args.recipes:
        name, _, folders = item.partition("=")
        per_seed = []
        for folder in folders.split(","):
            results = json.loads((Path(folder) / "results.json").read_text())["results"]
            # the policy's row: not a ground-truth row (an eye-fingertip policy's evaluation has two)
            row = next(v for k, v in results.items() if not k.startswith("ground truth"))
            angle = row.get("overall", {}).get("angle_deg")
            angles = {"angle_median_deg": angle["median"], "angle_p90_deg": angle["p90"]} if angle else {}
            # the folder's name only: a path of this machine means nothing in the repository
            per_seed.append({m: row[m]["mean"] for m in METRICS} | angles | {"evaluation": Path(folder).name,
                                                                              "split": results_split(folder)})
        measured = [m for m in shown if all(m in seed for seed in per_seed)]
        stats = {m: seed_stats([s[m] for s in per_seed]) for m in measured}
        out[name] = {"seeds": per_seed, "over_seeds": stats}
        cells = []
        for m in shown:
            if m not in stats:
                cells.append("-")
                continue
            s = stats[m]
            ci = "" if s["ci95"] is None else f" [{s['ci95'][0]:.3g}, {s['ci95'][1]:.3g}]"
            cells.append(f"{s['mean']:.3g} ± {s['sd']:.2g}{ci}")
        print(f"| `{name}` | {len(per_seed)} | " + " | ".join(cells) + " |")
    # Recipes measured in earlier runs of this script stay: each carries the environment it was measured in.
    earlier = json.loads(Path(args.out).read_text()) if Path(args.out).is_file() else {}
    recipes = {name: {**record, "environment": record.get("environment", earlier.get("environment"))}
               for name, record in earlier.get("recipes", {}).items()}
    recipes |= {name: {**record, "environment": environment_record()} for name, record in out.items()}
    write_text_atomic(args.out, json.dumps({"recipes": dict(sorted(recipes.items()))}, indent=2))
    bundled = json.loads(Path(args.bundled).read_text()) if Path(args.bundled).is_file() else {}
    for name, record in out.items():
        bundled[name] = {"seeds": len(record["seeds"]), "split": record["seeds"][0]["split"],
                         "bundled_seed": {m: record["seeds"][0][m] for m in METRICS},
                         "over_seeds": {m: {k: record["over_seeds"][m][k] for k in ("mean", "sd", "ci95", "n")}
                                        for m in METRICS},
                         "how": how.get(name, "deixis train NAME --seeds 1-2 at the bundled policy's samples")
                                + f"; deixis evaluate each on the {record['seeds'][0]['split']} split; "
                                  "benchmarks/seed_spread.py"}
    write_text_atomic(args.bundled, json.dumps(dict(sorted(bundled.items())), indent=1) + "\n")


def results_split(folder: str) -> str:
    return json.loads((Path(folder) / "results.json").read_text()).get("selection", "test")


if __name__ == "__main__":
    main()
