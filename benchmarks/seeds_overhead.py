"""Wall time of ``deixis train CONFIG --seeds 0-2`` on a local Ray cluster against three plain ``deixis train``
runs one after another (the issue's goal: Ray's overhead at most 10%), and of ``--seeds 0-2 --sequential``.

Each arm is a fresh ``deixis`` process (as a user types it), timed from start to exit, arms interleaved so that
a change in the machine's load falls on all of them; medians over ``--repeats``. Writes
benchmarks/results/seeds_overhead.json (or --out FILE).

    .venv/bin/python benchmarks/seeds_overhead.py [--config quick] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from deixis.fileio import write_text_atomic
from deixis.provenance import environment_record

ROOT = Path(__file__).resolve().parents[1]
SEEDS = (0, 1, 2)


def timed(args: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "deixis.cli", *args, "--no-progress"], check=True, cwd=ROOT,
                   stdout=subprocess.DEVNULL, env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    return time.perf_counter() - start


def ray_fixed_costs() -> dict[str, float]:
    """Seconds to start a local Ray cluster, and to import deixis' trainer (torch, MuJoCo) in a fresh worker."""
    code = """
import json, time
t = time.perf_counter()
import ray
ray.init(include_dashboard=False, logging_level="ERROR", log_to_driver=False)
started = time.perf_counter() - t

@ray.remote
def imports():
    t = time.perf_counter()
    import deixis.multirun, deixis.training.trainer, deixis.evaluation.training_check
    return time.perf_counter() - t

print(json.dumps({"ray_init": started, "worker_imports": ray.get(imports.remote())}))
ray.shutdown()
"""
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT / "src")}).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="quick")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/seeds_overhead.json"))
    args = parser.parse_args()
    times: dict[str, list[float]] = {"plain_runs_one_after_another": [], "seeds_on_ray": [], "seeds_sequential": []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            base = Path(tmp) / str(r)
            times["plain_runs_one_after_another"].append(sum(
                timed(["train", args.config, "--seed", str(s), "--out", str(base / f"plain{s}")]) for s in SEEDS))
            times["seeds_on_ray"].append(timed(["train", args.config, "--seeds", "0-2", "--out", str(base / "ray")]))
            times["seeds_sequential"].append(timed(["train", args.config, "--seeds", "0-2", "--sequential",
                                                    "--out", str(base / "sequential")]))
            for key, value in ray_fixed_costs().items():
                times.setdefault(key, []).append(value)
            print({k: round(v[-1], 1) for k, v in times.items()}, flush=True)
    medians = {k: round(statistics.median(v), 1) for k, v in times.items()}
    result = {"config": args.config, "seeds": list(SEEDS), "repeats": args.repeats, "cpus": os.cpu_count(),
              "seconds": {k: [round(x, 1) for x in v] for k, v in times.items()}, "median_seconds": medians,
              "ray_over_plain": round(medians["seeds_on_ray"] / medians["plain_runs_one_after_another"], 3),
              "load_average": os.getloadavg(), "environment": environment_record()}
    write_text_atomic(args.out, json.dumps(result, indent=2))
    print(json.dumps({k: result[k] for k in ("median_seconds", "ray_over_plain")}, indent=2))


if __name__ == "__main__":
    main()
