"""Plain PD tracking of the reference clips (no learning): does the simulated body complete them upright, and
with what imitation reward, at the default physics step (1/240 s x 8), at 1/120 s x 4, and at 1/150 s x 5 and
1/120 s x 4 with half of the PD damping outside the torque limits (``SimConfig.physics.pd_unclamped_damping`` 0.5)?

Each env starts at its clip's frame 0 (``init="start"``, the reference's own state) and, every control step,
gets as action the reference's joint angles one control step ahead (``env.action_for_pose``), as
tests/test_sim_env.py and tests/test_sim_dataset_clips.py do. An episode is "completed upright" when it runs
to the clip's end without a fall (non-foot floor contact or pelvis below 0.55 m) or a physics blow-up.
Clip sets (default synthetic dataset, ``deixis.default_data.default_dataset``):

- ``dm32-bundled``: the 32 movements the bundled DM-32 policy was trained on (its policy file's training record,
  the old 32-clip ``dm32`` selection), cut to the ``dm32`` selection's phase;
- ``test``: the ``test`` selection (12 held-out front movements);
- ``single``: every single-target movement (the ``single`` selection).

With ``--noise SD`` (e.g. 0.2, the DM configs' action std) it also runs ``--episodes`` noisy episodes per clip of
each set, twice: from the clip's frame 0, and from a random frame of the clip in the reference's state (RSI, as
training starts most episodes); Gaussian noise of that std, in normalised action units (the policy's action
space, [-1, 1]), is added to the PD-tracking action every step (then clipped to [-1, 1] by the env), seeded
(``--seed``). It reports the fraction of episodes that end in a fall before the clip's end, and the mean
episode length. Prints one row per set and physics step and writes
benchmarks/results/pd_tracking.json. About 10 s per physics setting without noise, about 30 s with ``--noise 0.2``
(all three sets, 8 episodes per clip), on one core.

    .venv/bin/python benchmarks/pd_tracking.py [--sets dm32-bundled test single] [--noise 0.2]
        [--episodes 8] [--seed 0] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# Physics settings compared (SimConfig fields); pd_unclamped_damping 0.5 removes the saturation chatter that
# coarse steps suffer from (SimConfig, benchmarks/physics_candidates.py).
PHYSICS = {"1/240 s x 8": {"timestep": 1.0 / 240.0, "substeps": 8},
           "1/120 s x 4": {"timestep": 1.0 / 120.0, "substeps": 4},
           "1/150 s x 5, unclamped damping 0.5": {"timestep": 1.0 / 150.0, "substeps": 5,
                                                  "pd_unclamped_damping": 0.5},
           "1/120 s x 4, unclamped damping 0.5": {"timestep": 1.0 / 120.0, "substeps": 4,
                                                  "pd_unclamped_damping": 0.5}}
SETS = ("dm32-bundled", "test", "single")


def clip_set(ds, name: str) -> tuple[list, list[str], dict]:
    """(clips, movement names 'take#index', notes) of one clip set."""
    from deixis.dataset import MovementRef

    notes: dict = {}
    if name == "dm32-bundled":
        from deixis.rl.policy import load_policy

        record = load_policy("dm32").meta["training"]["dataset"]
        names = list(record["movements"])
        refs = [MovementRef(n.rsplit("#", 1)[0], int(n.rsplit("#", 1)[1])) for n in names]
        phase = ds.selection("dm32").phase
        notes = {"source": "load_policy('dm32').meta['training']['dataset']['movements']", "phase": phase,
                 "record_content_hash": record.get("content_hash"),
                 "record_generator_version": record.get("generator_version"),
                 "dataset_generator_version": ds.info.get("generator_version")}
        return [ds.movement_clip(r, phase=phase) for r in refs], names, notes
    sel = ds.selection(name)
    notes = {"source": f"selection {name!r}", "phase": sel.phase}
    return ds.selection_clips(name), [f"{r.take}#{r.index}" for r in sel.refs], notes


def track(clips: list, timestep: float, substeps: int, noise: float = 0.0, episodes: int = 1,
          seed: int = 0, init: str = "start", **sim) -> dict:
    """Run ``episodes`` PD-tracking episodes of every clip (all in one batch), from frame 0 (``init="start"``)
    or from a random frame of the clip in its reference state (``init="rsi"``), to the clip's end. ``sim``: other
    SimConfig fields (e.g. ``pd_unclamped_damping``)."""
    from deixis.sim import PointingVecEnv, SimConfig

    n_clips = len(clips)
    n = n_clips * episodes
    config = SimConfig().with_updates(timestep=timestep, substeps=substeps, nthread=1, **sim)
    env = PointingVecEnv(n, clips, config, autoreset=False)
    clip_of = np.tile(np.arange(n_clips), episodes)
    env.reset(seed=seed, options={"clip": clip_of, "init": init})
    start_time = env.ref_time.copy()
    survived = np.zeros(n)  # s of the clip each episode ran before it ended
    rng = np.random.default_rng(seed)
    alive = np.ones(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    blown = np.zeros(n, dtype=bool)
    imitation, velocity_term, joint_speed_sq = [], [], []
    for _ in range(10_000):
        action = env.reference_tracking_action()
        if noise:
            action = action + noise * rng.standard_normal(action.shape)
        *_, terminated, truncated, info = env.step(action)
        imitation.append(np.where(alive, info["reward_imitation"], np.nan))
        velocity_term.append(np.where(alive, info["reward_velocity"], np.nan))
        joint_speed_sq.append(np.where(alive[:, None], env.physics.qvel[:, 6:] ** 2, np.nan))
        fell |= alive & info["fell"]
        blown |= alive & info["physics_failure"]
        ended = alive & (terminated | truncated)
        survived[ended] = env.ref_time[ended] - start_time[ended]
        alive &= ~ended
        if not alive.any():
            break
    env.close()
    per_episode = np.nanmean(np.array(imitation), axis=0)  # mean imitation reward over each episode's steps
    per_clip = per_episode.reshape(episodes, n_clips).mean(0)
    failed = fell | blown
    return {"episodes": int(n), "fell": int(fell.sum()), "physics_failures": int(blown.sum()),
            "completed": int((~failed).sum()), "fall_fraction": round(float(failed.mean()), 4),
            "mean_episode_s": round(float(survived.mean()), 3),
            "mean_time_to_fall_s": round(float(survived[failed].mean()), 3) if failed.any() else None,
            "mean_imitation": round(float(per_clip.mean()), 4), "min_imitation": round(float(per_clip.min()), 4),
            # The imitation reward's joint-velocity term and the RMS joint speed (rad/s) over the steps run:
            # torque-saturation chatter shows in both.
            "mean_velocity_term": round(float(np.nanmean(velocity_term)), 4),
            "joint_speed_rms": round(float(np.sqrt(np.nanmean(joint_speed_sq))), 3),
            "failed_clip_index": sorted({int(i) for i in clip_of[failed]}),
            "per_clip_imitation": [round(float(v), 4) for v in per_clip]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", nargs="+", default=list(SETS), choices=SETS)
    parser.add_argument("--noise", type=float, default=0.0,
                        help="also run noisy episodes: action noise std in normalised action units (e.g. 0.2)")
    parser.add_argument("--episodes", type=int, default=8, help="noisy episodes per clip (with --noise)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the action noise")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "pd_tracking.json"),
                        help="JSON result file (default: benchmarks/results/pd_tracking.json)")
    args = parser.parse_args()

    import torch

    torch.set_num_threads(1)
    from deixis.default_data import default_dataset

    ds = default_dataset(progress=False)
    start = time.perf_counter()
    rows, sets = [], {}
    for name in args.sets:
        clips, names, notes = clip_set(ds, name)
        sets[name] = {"movements": names, **notes}
        for label, physics in PHYSICS.items():
            r = track(clips, **physics)
            r["failed_movements"] = [names[i] for i in r.pop("failed_clip_index")]
            rows.append({"set": name, "physics": label, "noise": 0.0, "init": "start", "clips": len(clips), **r})
            for init in ("start", "rsi") if args.noise else ():
                r = track(clips, **physics, noise=args.noise, episodes=args.episodes, seed=args.seed, init=init)
                r["failed_movements"] = [names[i] for i in r.pop("failed_clip_index")]
                rows.append({"set": name, "physics": label, "noise": args.noise, "init": init,
                             "clips": len(clips), **r})

    print(f"{'set':<13} {'physics':<36} {'noise':>5} {'init':>5} {'episodes':>8} {'upright':>9} {'falls':>6} "
          f"{'ep. s':>6} {'r_I mean':>8} {'r_I min':>8}  failed")
    for r in rows:
        failed = ", ".join(r["failed_movements"]) if not r["noise"] else f"{len(r['failed_movements'])} clips"
        print(f"{r['set']:<13} {r['physics']:<36} {r['noise']:>5.2f} {r['init']:>5} {r['episodes']:>8} "
              f"{r['completed']:>4}/{r['episodes']:<4} {r['fall_fraction']:>6.1%} {r['mean_episode_s']:>6.2f} "
              f"{r['mean_imitation']:>8.3f} "
              f"{r['min_imitation']:>8.3f}  {failed}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"dataset": str(ds.root), "generator_version": ds.info.get("generator_version"),
            "init": "start: the clip's frame 0 (the reference's own state); rsi: a uniformly random frame of "
                    "the clip (at least one step before its end), in the reference's state, seeded",
            "noise_seed": args.seed, "noisy_episodes_per_clip": args.episodes if args.noise else 0,
            "seconds": round(time.perf_counter() - start, 1), "cpu_count": os.cpu_count(),
            "machine": platform.machine(), "python": platform.python_version()}
    out.write_text(json.dumps({"meta": meta, "rows": rows, "sets": sets}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
