"""Where a training iteration's learner time goes: the PPO update, the AMP discriminator update, the style reward
and the rollout's per-step policy and value forwards, against what a plain float32 matrix product reaches.

    .venv/bin/python benchmarks/update_profile.py [--experiments amp-fr configs/ablations/amp-fr-fast.yaml] [--repeats 4]
        [--out benchmarks/results/update_profile.json]

For each experiment it collects one real rollout (``train.num_envs`` x ``train.steps_per_iteration``), then times
each learner part on that same data at 1 and 2 torch threads, restoring the networks, optimisers and replay
buffer after every repeat, outside the clock, so that each one starts from the same state (medians of
``--repeats``, the first dropped as a warm-up). ``ppo_gflops`` is the PPO update's arithmetic rate: forward and backward (3x the forward's multiply-adds,
2 flops each) of actor and critic over the samples times the epochs. ``matmul_gflops`` is a 512x512x512 float32
product on one thread, the machine's practical ceiling. Under a minute; a shared machine moves these numbers,
so read them as shares.
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from deixis.fileio import write_text_atomic
from deixis.provenance import environment_record

ROOT = Path(__file__).resolve().parents[1]


def timed(fn, repeats: int, learner=None) -> float:
    """Median seconds of ``fn()`` over ``repeats`` (the first dropped); with ``learner`` (an object with
    ``state_dict``/``load_state_dict``), its state is put back after every call, outside the clock."""
    saved = copy.deepcopy(learner.state_dict()) if learner is not None else None
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
        if learner is not None:
            learner.load_state_dict(copy.deepcopy(saved))
    return statistics.median(times[1:]) if len(times) > 1 else times[0]


def matmul_gflops(size: int = 512, repeats: int = 30) -> float:
    torch.set_num_threads(1)
    a, b = torch.randn(size, size), torch.randn(size, size)
    return 2 * size**3 / timed(lambda: a @ b, repeats) / 1e9


def multiply_adds(network: torch.nn.Module) -> int:
    return sum(layer.in_features * layer.out_features for layer in network.modules()
               if isinstance(layer, torch.nn.Linear))


def profile(name: str, repeats: int) -> dict:
    from deixis.experiments import load_experiment
    from deixis.rl.ppo import collect_rollout
    from deixis.training.trainer import StepRecorder, Trainer

    exp = load_experiment(name)
    exp.sim = exp.sim.with_updates(nthread=1)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(exp, Path(tmp) / "run", progress=False, tensorboard=False)
        torch.set_num_threads(1)
        obs, _ = trainer.env.reset(seed=0)
        recorder = StepRecorder()
        rollout, _ = collect_rollout(trainer.env, trainer.ppo, obs, exp.train.steps_per_iteration, on_step=recorder)
        ppo, amp = trainer.ppo, trainer.amp
        features = np.concatenate(recorder.amp_obs) if amp is not None else None
        row = {"experiment": exp.name, "samples_per_iteration": rollout.num_samples,
               "act_ms_per_step": 1e3 * timed(lambda: ppo.act(obs), 20 * repeats)}
        for threads in (1, 2):
            torch.set_num_threads(threads)

            ppo_s = timed(lambda: ppo.update(rollout), repeats, learner=ppo)
            part = {"ppo_update_s": ppo_s}
            flops = (6 * (multiply_adds(ppo.actor) + multiply_adds(ppo.critic)) * rollout.num_samples
                     * exp.ppo.epochs)
            part["ppo_gflops"] = flops / ppo_s / 1e9
            if amp is not None:
                rng = np.random.default_rng(0)
                part["amp_update_s"] = timed(lambda: amp.update(features, trainer.reference, rng), repeats,
                                             learner=amp)
                part["style_reward_s"] = timed(lambda: amp.style_reward(features), repeats)
            row[f"threads={threads}"] = part
        trainer.env.close()
    torch.set_num_threads(1)
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiments", nargs="+", default=["amp-fr", "configs/ablations/amp-fr-fast.yaml"])
    parser.add_argument("--repeats", type=int, default=4, help="timed repeats per part (the first is a warm-up)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "update_profile.json"))
    args = parser.parse_args(argv)
    if args.repeats < 2:
        parser.error("--repeats must be at least 2 (the first is a warm-up)")

    ceiling = matmul_gflops()
    rows = [profile(name, args.repeats) for name in args.experiments]
    print(f"float32 512x512x512 product, 1 thread: {ceiling:.0f} GFLOPS")
    print(f"{'experiment':<14}{'threads':>8}{'PPO s':>8}{'GFLOPS':>8}{'AMP s':>8}{'style s':>8}{'act ms/step':>12}")
    for row in rows:
        for threads in (1, 2):
            part = row[f"threads={threads}"]
            print(f"{row['experiment']:<14}{threads:>8}{part['ppo_update_s']:>8.3f}{part['ppo_gflops']:>8.0f}"
                  f"{part.get('amp_update_s', float('nan')):>8.3f}{part.get('style_reward_s', float('nan')):>8.3f}"
                  f"{row['act_ms_per_step']:>12.2f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, json.dumps({"matmul_gflops_one_thread": ceiling, "rows": rows,
                                       "environment": environment_record()}, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
