"""Where an env step's time goes: MuJoCo's own stage timers for one humanoid, and the env's split between the
batched physics call and everything else (observations, rewards, terminations, resets: numpy).

    .venv/bin/python benchmarks/env_profile.py [--steps 300] [--envs 64] [--out benchmarks/results/env_profile.json]

Part 1 steps one MjData of the humanoid (1/240 s; 8 substeps per control step) under the same small random actions
around the rest pose as ``env_throughput.py`` and reads ``data.timer``: per stage, microseconds per ``mj_step``
and its share of the step, plus the contact count and solver iterations. Part 2 times ``PointingVecEnv.step``
with one MuJoCo thread, and its ``physics.step`` calls alone, on N envs; the difference is the env's own numpy
work. One torch-free run, under a minute; medians of ``--repeats`` repeats. Quote it as shares, not as speeds:
the machine is shared.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from deixis.fileio import write_text_atomic
from deixis.provenance import environment_record

STAGES = ("POSITION", "POS_KINEMATICS", "POS_INERTIA", "POS_COLLISION", "POS_MAKE", "POS_PROJECT", "VELOCITY",
          "ACTUATION", "CONSTRAINT", "ADVANCE")


def small_actions(steps: int, num_envs: int) -> np.ndarray:
    """Small random actions around the rest pose (a = 0), as in env_throughput.py."""
    return np.random.default_rng(0).uniform(-0.05, 0.05, size=(steps, num_envs, 28))


def mujoco_stages(steps: int, substeps: int = 8, timestep: float = 1.0 / 240.0) -> dict:
    import mujoco

    from deixis.body import humanoid
    from deixis.sim import ActionMap
    from deixis.sim.physics import build_model

    h = humanoid()
    model = build_model(timestep)
    data = mujoco.MjData(model)
    data.qpos[:] = h.qpos(*h.standing_root(), h.rest_pose())
    mujoco.mj_forward(model, data)
    targets = ActionMap(0.1).to_targets(small_actions(steps, 1)[:, 0])
    for t in data.timer:
        t.duration, t.number = 0.0, 0
    contacts, iterations = [], []
    for ctrl in targets:
        data.ctrl[:] = ctrl
        for _ in range(substeps):
            mujoco.mj_step(model, data)
            contacts.append(int(data.ncon))
            iterations.append(int(data.solver_niter[0]))
    step = data.timer[mujoco.mjtTimer.mjTIMER_STEP]
    per_step = step.duration / max(step.number, 1) * 1e6  # timer durations are in seconds here
    stages = {}
    for name in STAGES:
        t = data.timer[getattr(mujoco.mjtTimer, f"mjTIMER_{name}")]
        us = t.duration / max(step.number, 1) * 1e6
        stages[name.lower()] = {"us_per_step": round(us, 2), "share_of_step": round(us / per_step, 3)}
    return {"us_per_mj_step": round(per_step, 2), "stages": stages,
            "solver": mujoco.mjtSolver(int(model.opt.solver)).name.removeprefix("mjSOL_").lower(),
            "solver_iterations_limit": int(model.opt.iterations), "mean_contacts": round(float(np.mean(contacts)), 2),
            "mean_solver_iterations": round(float(np.mean(iterations)), 2)}


def env_split(num_envs: int, steps: int, repeats: int) -> dict:
    from deixis.sim import PointingVecEnv, SimConfig
    from deixis.sim.demo_clips import pointing_clip

    clips = [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2)]
    env = PointingVecEnv(num_envs, clips, SimConfig().with_updates(nthread=1))
    actions = small_actions(steps, num_envs)
    physics_step = env.physics.step
    spent = {"physics": 0.0}

    def timed_physics(ctrl):
        start = time.perf_counter()
        try:
            return physics_step(ctrl)
        finally:
            spent["physics"] += time.perf_counter() - start

    env.physics.step = timed_physics
    totals, physics = [], []
    for _ in range(repeats):
        env.reset(seed=0)
        spent["physics"] = 0.0
        start = time.perf_counter()
        for a in actions:
            env.step(a)
        totals.append(time.perf_counter() - start)
        physics.append(spent["physics"])
    env.close()
    total, phys = statistics.median(totals), statistics.median(physics)
    return {"num_envs": num_envs, "control_steps": steps, "env_steps_per_s": round(num_envs * steps / total),
            "physics_share": round(phys / total, 3), "env_numpy_share": round(1 - phys / total, 3),
            "us_per_env_step": round(total / (num_envs * steps) * 1e6, 1),
            "us_physics_per_env_step": round(phys / (num_envs * steps) * 1e6, 1)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300, help="control steps (30 Hz) per measurement")
    parser.add_argument("--envs", type=int, default=64, help="envs in the batched part")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default="benchmarks/results/env_profile.json", help="JSON output")
    args = parser.parse_args(argv)

    stages = mujoco_stages(args.steps)
    split = env_split(args.envs, args.steps // 2, args.repeats)
    print(f"one mj_step of the humanoid: {stages['us_per_mj_step']:.1f} us ({stages['solver']} solver, "
          f"{stages['mean_contacts']:.1f} contacts, {stages['mean_solver_iterations']:.1f} solver iterations on average)")
    print(f"{'stage':<16}{'us/step':>10}{'share':>8}")
    for name, row in stages["stages"].items():
        print(f"{name:<16}{row['us_per_step']:>10.2f}{row['share_of_step']:>8.1%}")
    print(f"\nPointingVecEnv, {split['num_envs']} envs, 1 MuJoCo thread: {split['env_steps_per_s']:,} env steps/s; "
          f"physics {split['physics_share']:.0%}, the env's numpy work {split['env_numpy_share']:.0%} "
          f"({split['us_per_env_step']} us per env step, {split['us_physics_per_env_step']} of them physics)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    import os

    write_text_atomic(out, json.dumps({"environment": environment_record(), "load_average_1min": os.getloadavg()[0],
                                       "mujoco": stages, "env": split},
                                      indent=2) + "\n")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
