"""Env steps per second of the deixis pointing environment, PyBullet's DeepMimic humanoid env, and raw mj_step.

    .venv/bin/python benchmarks/env_throughput.py [--quick] [--out benchmarks/results/env_throughput.json]

One env step is one 30 Hz control step, 8 physics substeps of 1/240 s for every simulator (both defaults). More
rows run ours on coarser steps: 1/120 s x 4 (about twice as fast, but DM-32 did not learn to balance on it), and
amp-fr-fast's physics, 1/150 s x 5 with half the PD damping outside the torque limits, on one and two threads. Ours runs
deepmimic mode on two demo pointing clips with small random actions around the rest pose (so observations,
imitation + pointing rewards, terminations and autoresets are all in the timing). PyBullet's env is
``pybullet_envs.deep_mimic``'s HumanoidDeepBulletEnv (walk clip; needs the ``bench`` extra) with the old-gym and
pkg_resources modules it imports stubbed from gymnasium and packaging, without touching the package. Raw physics is
a Python loop of mj_step on one MjData of our model: the single-thread physics limit. Medians over repeats.

JSON: ``ours_steps_per_s`` (best configuration), ``ours`` (every configuration), ``pybullet_steps_per_s``,
``raw_physics_steps_per_s``, ``ratio_vs_pybullet`` (ours best / pybullet), ``overhead_vs_raw`` (raw physics
steps/s over ours with one thread, N=64: 1.0 means no cost beyond physics), and ``ours_fast_physics`` /
``ratio_vs_pybullet_fast_physics`` (amp-fr-fast's physics, per thread count).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
import types
from pathlib import Path

from typing import Callable

import numpy as np
from tqdm import tqdm

from deixis.fileio import write_text_atomic


class Clock:
    """Wall-clock and process CPU seconds of a ``with`` block (CPU time is less sensitive to other jobs)."""

    def __enter__(self) -> "Clock":
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu


Bench = Callable[[], tuple[int, Clock]]  # one timed run: (env steps, its clock)
COARSE = "at 1/120 s x 4, threads=1 N=64"
FAST = "at 1/150 s x 5, damping 0.5, threads={} N=64"  # amp-fr-fast's physics
FAST_PHYSICS = {"timestep": 1.0 / 150.0, "substeps": 5, "pd_unclamped_damping": 0.5}


def demo_actions(steps: int, num_envs: int) -> np.ndarray:
    """Small random actions around the rest pose (a = 0), the same sequence for every simulator of ours."""
    return np.random.default_rng(0).uniform(-0.05, 0.05, size=(steps, num_envs, 28))


def ours(num_envs: int, nthread: int, steps: int, **physics: float) -> tuple[Bench, Bench]:
    """Timed runs of the full env step, and of its batched physics call alone (same actions, no resets).
    ``physics`` overrides the default timestep / substeps."""
    from deixis.sim import PointingVecEnv, SimConfig
    from deixis.sim.demo_clips import pointing_clip

    clips = [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2)]
    env = PointingVecEnv(num_envs, clips, SimConfig().with_updates(nthread=nthread, **physics))
    env.reset(seed=0)
    actions = demo_actions(steps, num_envs)
    for a in actions[:5]:
        env.step(a)

    def full() -> tuple[int, Clock]:
        with Clock() as clock:
            for a in actions:
                env.step(a)
        return num_envs * steps, clock

    def physics_only() -> tuple[int, Clock]:
        targets = [env.actions.to_targets(a) for a in actions]
        with Clock() as clock:
            for ctrl in targets:
                env.physics.step(ctrl)
        env.reset(seed=0)
        return num_envs * steps, clock

    return full, physics_only


def raw_physics(timestep: float, substeps: int, steps: int) -> Bench:
    """A Python loop of mj_step on one MjData of our model, driven by the same kind of actions."""
    import mujoco

    from deixis.body import humanoid
    from deixis.sim import ActionMap
    from deixis.sim.physics import build_model

    h = humanoid()
    model = build_model(timestep)
    data = mujoco.MjData(model)
    targets = ActionMap(0.1).to_targets(demo_actions(steps, 1)[:, 0])

    def run() -> tuple[int, Clock]:
        mujoco.mj_resetData(model, data)
        data.qpos[:] = h.qpos(*h.standing_root(), h.rest_pose())
        mujoco.mj_forward(model, data)
        with Clock() as clock:
            for ctrl in targets:
                data.ctrl[:] = ctrl
                for _ in range(substeps):
                    mujoco.mj_step(model, data)
        return steps, clock

    return run


def _stub_old_gym() -> None:
    """pybullet_envs imports the retired ``gym``, ``pkg_resources`` and (for its logger) ``mpi4py``: map them onto
    what is installed, or a one-process MPI world."""
    import gymnasium
    from gymnasium.utils import seeding

    gym = types.ModuleType("gym")
    gym.Env, gym.spaces = gymnasium.Env, gymnasium.spaces
    gym.utils = types.ModuleType("gym.utils")
    gym.utils.seeding = seeding
    # pybullet_envs/__init__ registers its envs with old gym's registry: give it an inert one.
    registration = types.ModuleType("gym.envs.registration")
    registration.registry = types.SimpleNamespace(env_specs={})
    registration.register = lambda *args, **kwargs: None
    registration.make = registration.spec = None
    gym.envs = types.ModuleType("gym.envs")
    gym.envs.registration = registration
    sys.modules.setdefault("gym.envs", gym.envs)
    sys.modules.setdefault("gym.envs.registration", registration)
    sys.modules.setdefault("gym", gym)
    sys.modules.setdefault("gym.spaces", gymnasium.spaces)
    sys.modules.setdefault("gym.utils", gym.utils)
    sys.modules.setdefault("gym.utils.seeding", seeding)
    if "mpi4py" not in sys.modules:
        try:
            import mpi4py  # noqa: F401
        except ImportError:
            world = types.SimpleNamespace(Get_size=lambda: 1, Get_rank=lambda: 0)
            mpi = types.ModuleType("mpi4py")
            mpi.MPI = types.SimpleNamespace(COMM_WORLD=world)
            sys.modules["mpi4py"] = mpi
    if "pkg_resources" not in sys.modules:
        try:
            import pkg_resources  # noqa: F401
        except ImportError:
            from packaging.version import parse

            pkg = types.ModuleType("pkg_resources")
            pkg.parse_version = parse
            sys.modules["pkg_resources"] = pkg


def pybullet(steps: int) -> Bench | None:
    try:
        import pybullet  # noqa: F401
    except ImportError:
        print("pybullet is not installed (pip install -e '.[bench]'); skipping it", file=sys.stderr)
        return None
    _stub_old_gym()
    from pybullet_envs.deep_mimic.gym_env.deep_mimic_env import HumanoidDeepBulletEnv

    env = HumanoidDeepBulletEnv(renders=False, arg_file="run_humanoid3d_walk_args.txt")
    env.reset()
    rng = np.random.default_rng(0)
    dim = env.action_space.shape[0]
    actions = rng.uniform(-0.05, 0.05, size=(steps, dim))

    def run() -> tuple[int, Clock]:
        with Clock() as clock:
            for a in actions:
                _, _, done, _ = env.step(a)
                if done:
                    env.reset()
        return steps, clock

    return run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats (under a minute)")
    parser.add_argument("--out", default="benchmarks/results/env_throughput.json", help="JSON output path")
    args = parser.parse_args(argv)
    steps, repeats = (60, 3) if args.quick else (240, 5)
    from deixis.sim import SimConfig

    default = SimConfig()
    timestep, substeps = default.physics.timestep, default.physics.substeps
    coarse = {"timestep": 1.0 / 120.0, "substeps": 4}

    load_before = os.getloadavg()[0]
    benches: dict[str, Bench] = {}
    for nthread in (1, 2):
        for n in (16, 64):
            full, physics_only = ours(n, nthread, max(steps * 16 // n, 15))
            benches[f"threads={nthread} N={n}"] = full
            benches[f"physics only threads={nthread} N={n}"] = physics_only
    coarse_full, _ = ours(64, 1, max(steps // 4, 15), **coarse)
    benches[COARSE] = coarse_full
    for nthread in (1, 2):
        benches[FAST.format(nthread)], _ = ours(64, nthread, max(steps // 4, 15), **FAST_PHYSICS)
    benches["raw"] = raw_physics(timestep, substeps, steps * 4)
    bullet_bench = pybullet(steps)
    if bullet_bench is not None:
        benches["pybullet"] = bullet_bench
    # Repeats interleave the simulators, so that load from other processes hits them alike.
    samples: dict[str, list[float]] = {name: [] for name in benches}
    cpu_samples: dict[str, list[float]] = {name: [] for name in benches}
    for _ in tqdm(range(repeats), desc="repeats"):
        for name, bench in benches.items():
            count, clock = bench()
            samples[name].append(count / clock.wall)
            cpu_samples[name].append(count / clock.cpu)
    median = {name: statistics.median(v) for name, v in samples.items()}
    # Per CPU-second: robust to other jobs, meaningful for single-threaded runs only.
    per_cpu = {name: statistics.median(v) for name, v in cpu_samples.items()
               if "threads=2" not in name and not name.startswith("at ")}
    rows = {name: rate for name, rate in median.items() if name.startswith("threads=")}
    coarse_rate = median[COARSE]
    fast_rows = {nthread: median[FAST.format(nthread)] for nthread in (1, 2)}
    physics_rows = {name[len("physics only "):]: rate for name, rate in median.items() if name.startswith("physics")}
    raw, bullet = median["raw"], median.get("pybullet")

    best_name = max(rows, key=rows.get)
    best = rows[best_name]
    one_thread = rows["threads=1 N=64"]
    result = {
        "ours_steps_per_s": best, "ours_best_config": best_name, "ours": rows,
        "pybullet_steps_per_s": bullet, "raw_physics_steps_per_s": raw,
        "ratio_vs_pybullet": None if bullet is None else best / bullet,
        "ratio_vs_pybullet_one_thread": None if bullet is None else one_thread / bullet,
        "ours_at_1_120_s_steps_per_s": coarse_rate,
        "ratio_vs_pybullet_at_1_120_s": None if bullet is None else coarse_rate / bullet,
        "ours_fast_physics": {f"threads={k} N=64": v for k, v in fast_rows.items()},
        "ratio_vs_pybullet_fast_physics": None if bullet is None else
            {f"threads={k} N=64": v / bullet for k, v in fast_rows.items()},
        "overhead_vs_raw": raw / one_thread,
        "ours_physics_only_steps_per_s": physics_rows,
        "steps_per_cpu_s": per_cpu,
        "ratio_vs_pybullet_per_cpu_s": None if bullet is None else per_cpu["threads=1 N=64"] / per_cpu["pybullet"],
        "overhead_vs_raw_per_cpu_s": per_cpu["raw"] / per_cpu["threads=1 N=64"],
        "env_overhead_vs_own_physics": {k: physics_rows[k] / rows[k] for k in rows},
        "timestep": timestep, "substeps": substeps, "control_hz": 30, "quick": args.quick, "repeats": repeats,
        "cpu_count": os.cpu_count(), "machine": platform.processor() or platform.machine(),
        # Other processes share the CPUs: the 1-minute load average before and after the timed runs.
        "load_average": [load_before, os.getloadavg()[0]],
    }
    print(f"{'simulator':<40}{'env steps/s':>14}")
    for name, rate in rows.items():
        print(f"{'deixis ' + name:<40}{rate:>14.0f}")
    print(f"{'deixis ' + COARSE:<40}{coarse_rate:>14.0f}")
    for nthread, rate in fast_rows.items():
        print(f"{'deixis ' + FAST.format(nthread):<40}{rate:>14.0f}")
    print(f"{'pybullet DeepMimic humanoid':<40}{(bullet or float('nan')):>14.0f}")
    print(f"{f'raw mj_step x{substeps} (1 thread)':<40}{raw:>14.0f}")
    for name, rate in physics_rows.items():
        print(f"{'batched physics alone ' + name:<40}{rate:>14.0f}")
    if bullet:
        print(f"ratio vs pybullet: {result['ratio_vs_pybullet']:.1f}x (best), "
              f"{result['ratio_vs_pybullet_one_thread']:.1f}x (1 thread, N=64), "
              f"{result['ratio_vs_pybullet_at_1_120_s']:.1f}x (1 thread, N=64, ours at 1/120 s x 4)")
        fast_ratio = result["ratio_vs_pybullet_fast_physics"]
        print(f"ratio vs pybullet on amp-fr-fast's physics (1/150 s x 5, N=64): "
              f"{fast_ratio['threads=2 N=64']:.1f}x (2 threads), {fast_ratio['threads=1 N=64']:.1f}x (1 thread)")
    print(f"overhead vs raw physics (1 thread, N=64): {result['overhead_vs_raw']:.2f}x")
    if bullet:
        print(f"per CPU-second (1 thread, N=64): {result['ratio_vs_pybullet_per_cpu_s']:.1f}x pybullet, "
              f"{result['overhead_vs_raw_per_cpu_s']:.2f}x raw physics cost")
    print(f"load average {load_before:.2f} before, {result['load_average'][1]:.2f} after "
          f"({os.cpu_count()} CPUs shared with other processes)")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
