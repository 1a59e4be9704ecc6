"""Does a policy told its tempo keep the rise it is asked for? For each asked rise, the policy runs from rest
toward every held-out target of a split for the recorded movement's duration, and its rollout is read as
`deixis evaluate --kinematics` reads it (the segmenter's rise, foot to foot; peak wrist speed; when the speed
peaks within the rise; the stroke, to 5 % of the peak speed, leaves out the corrections a rise counts). Each row gives the median achieved rise, its ratio to the asked one and the share of
movements within 15 % of it, and how far the policy still points off when the asked rise has passed (median
angle under its rule; the schedule it was paid on is at 0 there) and at its best moment, beside the recordings
of the same movements. Deterministic rollouts, one MuJoCo
and one torch thread. Writes the table and a JSON.

    .venv/bin/python benchmarks/tempo_request.py POLICY [--split val360] [--rises 0.5,0.75,1.0,1.25,1.5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("rise_time_s", "stroke_time_s", "peak_speed_m_s", "peak_fraction")
WITHIN = 0.15  # the tolerance on an achieved rise


def main() -> None:
    import torch

    from deixis.default_data import default_dataset
    from deixis.errors import DeixisError
    from deixis.evaluation.kinematics import clip_kinematics, recordings_kinematics
    from deixis.evaluation.protocol import (control_steps, heldout_episodes, observes_tempo, qpos_clip,
                                            rollout_from_rest, trained_rise_s)
    from deixis.fileio import write_text_atomic
    from deixis.rl.policy import load_policy

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy")
    parser.add_argument("--split", default="val360")
    parser.add_argument("--rises", default="0.5,0.75,1.0,1.25,1.5", help="asked rises, s")
    parser.add_argument("--out", default=None, help="JSON (default: benchmarks/results/tempo_request_<policy>.json)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.policy)
    if not observes_tempo(policy):
        raise SystemExit(f"tempo_request: policy {policy.name} is not told its tempo (sim.observation.observe_tempo)")
    low, high = trained_rise_s(policy)
    rises = [float(v) for v in args.rises.split(",")]
    episodes = heldout_episodes(default_dataset(progress=False), args.split)
    targets, hands = np.stack([ep.target for ep in episodes]), [ep.hand for ep in episodes]
    durations = np.array([ep.duration for ep in episodes])
    steps = np.array([control_steps(d) for d in durations])

    def stats(rows: list[dict | None]) -> dict:
        out = {}
        for key in KEYS:
            v = np.array([r[key] for r in rows if r and r.get(key) is not None], float)
            out[key] = {"median": float(np.median(v)), "mean": float(v.mean()), "n": int(len(v))} if len(v) else None
        return out

    recorded = recordings_kinematics(episodes, "recordings")
    table = {"recordings": {**stats(recorded.rows), "found": recorded.found}}
    print(f"{policy.name} on {args.split} ({len(episodes)} movements; trained on rises {low:g}-{high:g} s)")
    print(f"{'asked rise':>10} | {'rise, median':>12} | {'ratio':>5} | {'within 15 %':>11} | {'stroke':>6} | "
          f"{'peak m/s':>8} | {'peak at':>7} | {'off at rise':>11} | {'best':>5} | found")
    for rise in rises:
        try:
            roll = rollout_from_rest(policy, targets, hands, durations, steps, rise=np.full(len(episodes), rise))
        except DeixisError as err:
            raise SystemExit(f"tempo_request: {err}") from None
        rows = [clip_kinematics(qpos_clip(roll.qpos[i, : steps[i] + 1], 1.0 / roll.dt), hands[i])[0]
                for i in range(len(episodes))]
        achieved = np.array([r["rise_time_s"] for r in rows if r], float)
        within = float(np.mean(np.abs(achieved / rise - 1.0) <= WITHIN)) if len(achieved) else 0.0
        s = stats(rows)
        angles = np.degrees(roll.angles)
        at_rise = np.clip(np.round(rise / roll.dt).astype(int), 0, steps)  # the step the asked rise ends on
        off_at_rise = float(np.nanmedian(angles[np.arange(len(episodes)), at_rise]))
        best = float(np.median([np.nanmin(angles[i, : steps[i] + 1]) for i in range(len(episodes))]))
        table[f"{rise:g}"] = {**s, "asked_s": rise, "ratio_median": float(np.median(achieved) / rise),
                              "within_15pct": within, "found": int(len(achieved)), "fell": int(roll.fell.sum()),
                              "inside_training": bool(low - 1e-9 <= rise <= high + 1e-9),
                              "angle_at_rise_deg_median": off_at_rise, "angle_best_deg_median": best}
        print(f"{rise:>10.2f} | {np.median(achieved):>12.2f} | {np.median(achieved) / rise:>5.2f} | {within:>11.0%} | "
              f"{s['stroke_time_s']['median']:>6.2f} | {s['peak_speed_m_s']['mean']:>8.2f} | "
              f"{s['peak_fraction']['median']:>7.2f} | {off_at_rise:>10.1f}° | {best:>4.1f}° | {len(achieved)}")
    rec = table["recordings"]
    print(f"{'recordings':>10} | {rec['rise_time_s']['median']:>12.2f} | {'':>5} | {'':>11} | "
          f"{rec['stroke_time_s']['median']:>6.2f} | {rec['peak_speed_m_s']['mean']:>8.2f} | "
          f"{rec['peak_fraction']['median']:>7.2f} | {'':>11} | {'':>5} | {rec['found']}")
    out = Path(args.out or ROOT / f"benchmarks/results/tempo_request_{policy.name}.json")
    write_text_atomic(out, json.dumps({"policy": policy.name, "split": args.split, "rises_trained_s": [low, high],
                                       "command": f"benchmarks/tempo_request.py {args.policy} --split {args.split} "
                                                  f"--rises {args.rises}",
                                       "rows": table}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
