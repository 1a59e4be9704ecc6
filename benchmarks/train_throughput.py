"""End-to-end training throughput: samples per second of ``deixis train`` (goal: >= 2,000 on 2 cores with the
default networks, PPO 512x256 / AMP discriminator 1024x512).

For each experiment (default: dm32 and amp-fr) and each MuJoCo thread count, runs a few real training iterations
(env reset, rollout, AMP, PPO update) on the experiment's reference clips and reports the median per iteration
of: rollout time, update time (AMP + PPO), and samples/s end to end. The first iteration is a warm-up and is not
counted. Writes benchmarks/results/train_throughput.json (or --out FILE).

    .venv/bin/python benchmarks/train_throughput.py [--experiments dm32 amp-fr] [--threads 1 2]
        [--update-threads 1 2] [--iterations 4]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from deixis.fileio import write_text_atomic
from deixis.provenance import environment_record

ROOT = Path(__file__).resolve().parents[1]


def measure(name: str, nthread: int, update_threads: int, iterations: int) -> dict:
    from deixis.experiments import load_experiment
    from deixis.rl import ppo as ppo_module
    from deixis.training.trainer import Trainer

    exp = load_experiment(name)
    exp.sim = exp.sim.with_updates(nthread=nthread)
    exp.train.update_threads = update_threads
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(exp, Path(tmp) / "run", progress=False, tensorboard=False)
        # Time the rollout separately by wrapping the collector the trainer calls.
        collect = ppo_module.collect_rollout
        rollout_times: list[float] = []

        def timed_collect(*args, **kwargs):
            start = time.perf_counter()
            out = collect(*args, **kwargs)
            rollout_times.append(time.perf_counter() - start)
            return out

        import deixis.training.trainer as trainer_module

        trainer_module.collect_rollout = timed_collect
        totals = []
        try:
            for _ in range(iterations + 1):
                start = time.perf_counter()
                trainer.iterate()
                totals.append(time.perf_counter() - start)
        finally:
            trainer_module.collect_rollout = collect
        trainer.env.close()
    samples = exp.train.samples_per_iteration
    total = statistics.median(totals[1:])
    rollout = statistics.median(rollout_times[1:])
    return {"experiment": exp.name, "mujoco_threads": nthread, "rollout_torch_threads": exp.train.torch_threads,
            "update_threads": update_threads,
            "num_envs": exp.train.num_envs, "samples_per_iteration": samples,
            "rollout_s": round(rollout, 3), "update_s": round(total - rollout, 3), "iteration_s": round(total, 3),
            "samples_per_s": round(samples / total), "rollout_samples_per_s": round(samples / rollout)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiments", nargs="+", default=["dm32", "amp-fr"])
    parser.add_argument("--threads", nargs="+", type=int, default=[1, 2], help="MuJoCo batch threads")
    parser.add_argument("--update-threads", nargs="+", type=int, default=[1, 2],
                        help="torch threads for the PPO/AMP update (train.update_threads; the rollout keeps 1)")
    parser.add_argument("--iterations", type=int, default=4, help="timed iterations per case (after one warm-up)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "train_throughput.json"),
                        help="JSON output (default: the committed results; give another file for a trial run)")
    args = parser.parse_args()

    rows = [measure(name, n, tt, args.iterations) for name in args.experiments for n in args.threads
            for tt in args.update_threads]
    header = f"{'experiment':<10} {'mj thr':>6} {'upd thr':>7} {'envs':>5} {'samples/it':>10} {'rollout s':>9} {'update s':>9} " \
             f"{'samples/s':>10} {'rollout/s':>10}"
    print(header)
    for r in rows:
        print(f"{r['experiment']:<10} {r['mujoco_threads']:>6} {r['update_threads']:>7} {r['num_envs']:>5} {r['samples_per_iteration']:>10} "
              f"{r['rollout_s']:>9.3f} {r['update_s']:>9.3f} {r['samples_per_s']:>10} {r['rollout_samples_per_s']:>10}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"cpu_count": os.cpu_count(), "machine": platform.machine(), "python": platform.python_version(),
            "load_average_1min": os.getloadavg()[0], **environment_record()}
    write_text_atomic(out, json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
