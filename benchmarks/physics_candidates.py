"""Cheaper physics at the same quality: env speed on one thread and PD-tracking quality of physics candidates,
each against the default (1/240 s x 8) measured in the same run.

    .venv/bin/python benchmarks/physics_candidates.py [--quick] [--only LABEL ...]
        [--out benchmarks/results/physics_candidates.json]

Candidates are SimConfig physics settings (timestep x substeps, ``pd_unclamped_damping``) and three model edits
the study tried and did not adopt (MuJoCo's island discovery off, Newton capped at 2 iterations, a heel sphere
and two toe spheres per foot instead of the box: 3 contact points instead of 4). Per candidate:

- speed: ``PointingVecEnv`` (N=64, nthread=1, deepmimic on the 12 ``test`` clips) driven by PD tracking of the
  reference plus Gaussian action noise of std 0.05 (amp-fr's policy std), autoreset on: env steps per
  CPU-second of the process (robust to other jobs on a shared machine) and per wall-clock second, medians over
  interleaved repeats, and the ratio to the default; the share of it spent in the batched physics call;
- MuJoCo under that workload (one MjData, its stage timers, which inflate absolute times): the share of an
  mj_step in the constraint solver and in the position stages, contacts and Newton iterations per mj_step;
- quality (``deixis.sim.pd_tracking.track`` on the 32 dm32-bundled movements): clean PD tracking from frame 0 (episodes
  completed upright, mean imitation reward r_I); noisy tracking from RSI starts, 8 episodes per clip, at std
  0.05 (seeds 0-2) and 0.2 (seed 0): the fraction that falls before the clip's end, r_I, its joint-velocity
  term, and the RMS joint speed (torque-saturation chatter raises both);
- robustness: physics failures (blow-ups) and the largest |qvel| under wild random actions N(0, 1), 64 envs x
  300 control steps.

The "1/960 s x 32" row (quality only) approximates the continuous-time behaviour of the default model.
About 10 minutes on one core (``--quick``: about 2, one noise seed and fewer repeats).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import mujoco
import numpy as np

from deixis.sim import physics
from deixis.sim.physics import build_model, move_damping_out_of_torque_limits

ROOT = Path(__file__).resolve().parents[1]
SPEED_ENVS, SPEED_STEPS, SPEED_NOISE = 64, 60, 0.05


@dataclass(frozen=True)
class Candidate:
    label: str
    sim: dict  # SimConfig fields
    edit: Callable[[float, float], mujoco.MjModel] | None = None  # replaces physics.build_model
    speed: bool = True  # measure its speed (the converged reference is too slow to be a candidate)
    note: str = ""


def _islands_off(timestep: float, unclamped_damping: float) -> mujoco.MjModel:
    model = build_model(timestep, unclamped_damping)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    return model


def _newton_two_iterations(timestep: float, unclamped_damping: float) -> mujoco.MjModel:
    model = build_model(timestep, unclamped_damping)
    model.opt.iterations = 2
    return model


def _tripod_feet(timestep: float, unclamped_damping: float) -> mujoco.MjModel:
    """Each foot box kept for its mass and looks but not colliding; three 1 cm spheres touch the floor at its
    heel centre and two front corners (the box touches with up to four corners)."""
    from deixis.body import asset_xml

    spec = mujoco.MjSpec.from_string(asset_xml())
    radius = 0.01
    for side in ("right", "left"):
        box = spec.geom(f"{side}_foot")
        (cx, _, cz), (hx, hy, hz) = box.pos, box.size
        box.contype = box.conaffinity = 0
        z = cz - hz + radius
        for name, x, y in (("heel", cx - hx, 0.0), ("toe_l", cx + hx, hy), ("toe_r", cx + hx, -hy)):
            spec.body(f"{side}_ankle").add_geom(name=f"{side}_{name}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                                                size=[radius, 0, 0], pos=[x, y, z], mass=0, friction=box.friction,
                                                contype=1, conaffinity=0, group=3)
    model = spec.compile()
    model.opt.timestep = timestep
    if unclamped_damping:
        move_damping_out_of_torque_limits(model, unclamped_damping)
    return model


def _coarse(den: int, unclamped: float = 0.0) -> dict:
    sim = {"timestep": 1.0 / den, "substeps": den // 30}
    return {**sim, "pd_unclamped_damping": unclamped} if unclamped else sim


CANDIDATES = (
    Candidate("default 1/240 s x 8", {}),
    Candidate("1/240 s x 8, unclamped damping 0.5", _coarse(240, 0.5)),
    Candidate("1/180 s x 6, unclamped damping 0.5", _coarse(180, 0.5)),
    Candidate("1/150 s x 5, unclamped damping 0.5", _coarse(150, 0.5)),
    Candidate("1/120 s x 4, unclamped damping 0.5", _coarse(120, 0.5)),
    Candidate("1/150 s x 5", _coarse(150)),
    Candidate("1/120 s x 4", _coarse(120)),
    Candidate("islands off", {}, _islands_off, note="bit-identical trajectories"),
    Candidate("Newton <= 2 iterations", {}, _newton_two_iterations),
    Candidate("tripod feet (3 spheres)", {}, _tripod_feet),
    Candidate("1/960 s x 32 (converged reference)", _coarse(960), speed=False),
)


@contextlib.contextmanager
def model_builder(candidate: Candidate) -> Iterator[None]:
    """Environments made inside this block build the candidate's model (BatchPhysics looks physics.build_model
    up when it is made)."""
    if candidate.edit is not None:
        physics.build_model = candidate.edit
    try:
        yield
    finally:
        physics.build_model = build_model


def _pd_actions(env, rng: np.random.Generator, noise: float) -> np.ndarray:
    return env.reference_tracking_action() + noise * rng.standard_normal((env.num_envs, 28))


class SpeedRun:
    """One candidate's env for timed runs: PD tracking + noise with autoreset, env.step and physics timed."""

    def __init__(self, candidate: Candidate, clips: list) -> None:
        from deixis.sim import PointingVecEnv, SimConfig

        with model_builder(candidate):
            self.env = PointingVecEnv(SPEED_ENVS, clips, SimConfig().with_updates(nthread=1, **candidate.sim))
        self.env.reset(seed=0)
        self.rng = np.random.default_rng(1)
        self.physics_cpu = 0.0
        physics_step = self.env.physics.step

        def timed(ctrl):
            start = time.process_time()
            try:
                return physics_step(ctrl)
            finally:
                self.physics_cpu += time.process_time() - start

        self.env.physics.step = timed

    def run(self) -> tuple[float, float, float]:
        """(CPU s, wall s, physics CPU s) of SPEED_STEPS env steps."""
        cpu = wall = 0.0
        self.physics_cpu = 0.0
        for _ in range(SPEED_STEPS):
            actions = _pd_actions(self.env, self.rng, SPEED_NOISE)
            c, w = time.process_time(), time.perf_counter()
            self.env.step(actions)
            cpu += time.process_time() - c
            wall += time.perf_counter() - w
        return cpu, wall, self.physics_cpu


def measure_speed(candidates: list[Candidate], clips: list, repeats: int) -> dict[str, dict]:
    runs = {c.label: SpeedRun(c, clips) for c in candidates if c.speed}
    samples: dict[str, list] = {label: [] for label in runs}
    for _ in range(repeats):  # interleaved, so that load from other processes hits every candidate alike
        for label, run in runs.items():
            samples[label].append(run.run())
    steps = SPEED_ENVS * SPEED_STEPS
    out = {}
    for label, rows in samples.items():
        cpu, wall, phys = (statistics.median(r[i] for r in rows) for i in range(3))
        out[label] = {"env_steps_per_cpu_s": round(steps / cpu), "env_steps_per_wall_s": round(steps / wall),
                      "physics_share": round(phys / cpu, 3)}
    base = out[candidates[0].label]
    for row in out.values():
        row["ratio_cpu"] = round(row["env_steps_per_cpu_s"] / base["env_steps_per_cpu_s"], 3)
        row["ratio_wall"] = round(row["env_steps_per_wall_s"] / base["env_steps_per_wall_s"], 3)
    return out


def mujoco_stages(candidate: Candidate, clips: list, control_steps: int = 300) -> dict:
    """Stage shares, contacts and solver iterations of one MjData following env 0's PD tracking + noise."""
    from deixis.sim import PointingVecEnv, SimConfig

    with model_builder(candidate):
        env = PointingVecEnv(1, clips, SimConfig().with_updates(nthread=1, **candidate.sim), autoreset=False)
    model = env.physics.model
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    contacts, iterations = [], []
    episode, done = 0, True
    for step in range(control_steps):
        if done:  # the next clip, from a random frame in its reference state
            env.reset(seed=episode, options={"clip": episode % len(clips), "init": "rsi"})
            data.qpos[:], data.qvel[:] = env.physics.qpos[0], env.physics.qvel[0]
            mujoco.mj_forward(model, data)
            episode += 1
        if step == 0:
            for timer in data.timer:
                timer.duration, timer.number = 0.0, 0
        data.ctrl[:] = env.actions.to_targets(_pd_actions(env, rng, SPEED_NOISE))[0]
        for _ in range(env.config.physics.substeps):
            mujoco.mj_step(model, data)
            contacts.append(data.ncon)
            iterations.append(data.solver_niter[0])
        env.ref_time += env.control_dt  # the env's clock only: its reference frames for the next action
        env.elapsed += env.control_dt
        done = data.qpos[2] < env.config.episode.fall_height or env.elapsed[0] >= env.episode_len[0] - 1e-9
    timer = data.timer
    step = timer[mujoco.mjtTimer.mjTIMER_STEP].duration
    return {"constraint_share": round(timer[mujoco.mjtTimer.mjTIMER_CONSTRAINT].duration / step, 3),
            "position_share": round(timer[mujoco.mjtTimer.mjTIMER_POSITION].duration / step, 3),
            "contacts_per_mj_step": round(float(np.mean(contacts)), 2),
            "solver_iterations_per_mj_step": round(float(np.mean(iterations)), 2)}


def wild_actions(candidate: Candidate) -> dict:
    from deixis.sim import PointingVecEnv, SimConfig
    from deixis.sim.demo_clips import pointing_clip

    clips = [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2)]
    with model_builder(candidate):
        env = PointingVecEnv(64, clips, SimConfig().with_updates(nthread=1, **candidate.sim))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    fastest = 0.0
    for _ in range(300):
        env.step(rng.normal(0.0, 1.0, (64, 28)))
        fastest = max(fastest, float(np.nan_to_num(np.abs(env.physics.qvel), nan=np.inf).max()))
    return {"physics_failures": int(env.physics_failures), "max_abs_qvel": round(fastest, 1)}


def quality(candidate: Candidate, clips: list, seeds: list[int]) -> dict:
    from deixis.sim import SimConfig
    from deixis.sim.pd_tracking import track

    config = SimConfig(**{"timestep": 1.0 / 240.0, "substeps": 8, "nthread": 1, **candidate.sim})
    keep = ("completed", "episodes", "fall_fraction", "mean_imitation", "min_imitation", "mean_velocity_term",
            "joint_speed_rms", "physics_failures")
    with model_builder(candidate):
        clean = track(clips, config)
        runs = {"clean": {k: clean[k] for k in keep}}
        for noise, noise_seeds in ((0.05, seeds), (0.2, seeds[:1])):
            rows = [track(clips, config, noise=noise, episodes=8, seed=s, init="rsi") for s in noise_seeds]
            runs[f"noise {noise} rsi"] = {
                "seeds": noise_seeds,
                **{k: round(float(np.mean([r[k] for r in rows])), 4) for k in keep},
                "fall_fraction_per_seed": [r["fall_fraction"] for r in rows]}
    return runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one noise seed, 3 speed repeats")
    parser.add_argument("--only", nargs="+", metavar="LABEL", help="candidates whose label starts with one of "
                        "these (the default is always measured too)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "physics_candidates.json"))
    args = parser.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    from deixis.dataset import MovementRef
    from deixis.default_data import default_dataset
    from deixis.provenance import environment_record
    from deixis.rl.policy import load_policy

    candidates = [c for i, c in enumerate(CANDIDATES)
                  if i == 0 or not args.only or any(c.label.startswith(o) for o in args.only)]
    ds = default_dataset(progress=False)
    test_clips = ds.selection_clips("test")
    dm32_phase = ds.selection("dm32").phase  # the bundled DM-32's 32 movements, as pd_tracking.py's dm32-bundled
    dm32_clips = [ds.movement_clip(MovementRef.from_name(n), phase=dm32_phase)
                  for n in load_policy("dm32").meta["training"]["dataset"]["movements"]]
    seeds = [0] if args.quick else [0, 1, 2]
    start, load_before = time.perf_counter(), os.getloadavg()[0]
    speed = measure_speed(candidates, test_clips, 3 if args.quick else 7)
    rows = []
    for c in candidates:
        row = {"label": c.label, "sim": c.sim, "model_edit": c.edit.__name__.lstrip("_") if c.edit else None,
               "note": c.note, "speed": speed.get(c.label), "mujoco": mujoco_stages(c, test_clips),
               "quality": quality(c, dm32_clips, seeds), "wild_actions": wild_actions(c)}
        rows.append(row)
        print(_line(row), flush=True)
    meta = {"environment": environment_record(), "seconds": round(time.perf_counter() - start, 1),
            "load_average_1min": [load_before, os.getloadavg()[0]],
            "speed_workload": f"PointingVecEnv N={SPEED_ENVS}, nthread=1, deepmimic, 12 test clips, PD tracking "
                              f"+ N(0, {SPEED_NOISE}) action noise, autoreset; {SPEED_STEPS} env steps per repeat",
            "quality_clips": "dm32-bundled (32 movements), pd_tracking.track"}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    from deixis.fileio import write_text_atomic

    write_text_atomic(out, json.dumps({"meta": meta, "candidates": rows}, indent=2) + "\n")
    print(f"wrote {out}", file=sys.stderr)
    return 0


def _line(row: dict) -> str:
    """One printed row: speed, clean and noisy PD tracking, wild actions."""
    s, q = row["speed"], row["quality"]
    clean, low, high = q["clean"], q["noise 0.05 rsi"], q["noise 0.2 rsi"]
    speed = f"{s['env_steps_per_cpu_s']:>6} /CPU-s ({s['ratio_cpu']:.2f}x)" if s else f"{'-':>6}{'':16}"
    return (f"{row['label']:<38} {speed}  clean {clean['completed']}/{clean['episodes']} "
            f"r_I {clean['mean_imitation']:.3f} | std 0.05: falls {low['fall_fraction']:.1%} "
            f"r_I {low['mean_imitation']:.3f} vel {low['mean_velocity_term']:.3f} |qv| {low['joint_speed_rms']:.2f}"
            f" | std 0.2: falls {high['fall_fraction']:.1%} | wild: {row['wild_actions']['physics_failures']} failures")


if __name__ == "__main__":
    raise SystemExit(main())
