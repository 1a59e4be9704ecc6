"""Plain PD tracking of the reference clips (no learning): does the simulated body complete them upright, and
with what imitation reward, at the default physics step (1/240 s x 8), at 1/120 s x 4, and at 1/150 s x 5 and
1/120 s x 4 with half of the PD damping outside the torque limits (``SimConfig.physics.pd_unclamped_damping`` 0.5)?

Each env starts at its clip's frame 0 (``init="start"``, the reference's own state) and, every control step,
gets as action the reference's joint angles one control step ahead (``deixis.sim.pd_tracking.track``), as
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
        refs = [MovementRef.from_name(n) for n in names]
        phase = ds.selection("dm32").phase
        notes = {"source": "load_policy('dm32').meta['training']['dataset']['movements']", "phase": phase,
                 "record_content_hash": record.get("content_hash"),
                 "record_generator_version": record.get("generator_version"),
                 "dataset_generator_version": ds.info.get("generator_version")}
        return [ds.movement_clip(r, phase=phase) for r in refs], names, notes
    sel = ds.selection(name)
    notes = {"source": f"selection {name!r}", "phase": sel.phase}
    return ds.selection_clips(name), [f"{r.take}#{r.index}" for r in sel.refs], notes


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
    from deixis.sim import SimConfig
    from deixis.sim.pd_tracking import track

    ds = default_dataset(progress=False)
    start = time.perf_counter()
    rows, sets = [], {}
    for name in args.sets:
        clips, names, notes = clip_set(ds, name)
        sets[name] = {"movements": names, **notes}
        for label, physics in PHYSICS.items():
            r = track(clips, SimConfig(nthread=1, **physics))
            r["failed_movements"] = [names[i] for i in r.pop("failed_clip_index")]
            rows.append({"set": name, "physics": label, "noise": 0.0, "init": "start", "clips": len(clips), **r})
            for init in ("start", "rsi") if args.noise else ():
                r = track(clips, SimConfig(nthread=1, **physics), noise=args.noise, episodes=args.episodes,
                          seed=args.seed, init=init)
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
