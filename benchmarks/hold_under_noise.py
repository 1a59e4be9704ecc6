"""How still is a hold under the training noise? A policy runs from rest toward every held-out target of a split,
its actions its mean plus Gaussian noise of each given std (0: the deterministic policy an evaluation reads),
and through the second after the asked rise (a policy not told its tempo: after DEFAULT_RISE_S) the table
gives the pointing wrist's speed, the pointing ray's rate of turn over each control step (median and p90),
the pointing angle, and what the hold term's two kernels (``sim.rewards.hold_reward``: on target at 10°, and
still by the wrist at 0.05 m/s or by the ray at 30°/s) would pay on average. A kernel far narrower than what
the noise alone moves pays nothing while the policy learns (design D48). Seeded; one MuJoCo and one torch
thread. Writes the table and a JSON.

    .venv/bin/python benchmarks/hold_under_noise.py POLICY [--split val360] [--stds 0,0.01,0.02,0.05]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
HOLD_S = 1.0  # the hold read: the second after the asked rise, as the trainer's hold check reads it
ON_TARGET_SD_DEG = 10.0
WRIST_SD = 0.05  # m/s: D42's stillness kernel
RAY_SD_DEG = 30.0  # deg/s: D48's


def hold_motion(policy, targets: np.ndarray, hands: list[str], std: float, seed: int) -> dict[str, np.ndarray]:
    """Per control step of the hold and per target: wrist speed (m/s), ray turn rate (deg/s), angle (deg)."""
    from deixis.evaluation.protocol import DEFAULT_RISE_S, control_steps, policy_env
    from deixis.sim import rewards as rw

    n = len(targets)
    env = policy_env(policy, n)
    obs, _ = env.reset(seed=seed, options={"init": "rest", "target": targets, "hand": hands,
                                           "duration": DEFAULT_RISE_S + HOLD_S + 0.1})
    rng = np.random.default_rng(seed)
    start, end = control_steps(DEFAULT_RISE_S), control_steps(DEFAULT_RISE_S + HOLD_S)
    before = rw.ray_direction(*env._ray(env._kinematics()))
    out = {"wrist_m_s": [], "ray_deg_s": [], "angle_deg": []}
    for step in range(1, end + 1):
        actions = policy.act(obs) + std * rng.standard_normal((n, policy.actor.log_std.numel()))
        obs, _, _, _, info = env.step(actions)
        kin = env._kinematics()
        after = rw.ray_direction(*env._ray(kin))
        if step > start:
            out["wrist_m_s"].append(np.linalg.norm(kin.linvel[np.arange(n), env._wrist[env.hand]], axis=-1))
            out["ray_deg_s"].append(np.degrees(rw.ray_turn_rate(before, after, env.control_dt)))
            out["angle_deg"].append(np.degrees(info["pointing_angle"]))
        before = after
    return {k: np.array(v) for k, v in out.items()}


def main() -> None:
    import torch

    from deixis.default_data import default_dataset
    from deixis.evaluation.protocol import heldout_episodes
    from deixis.fileio import write_text_atomic
    from deixis.provenance import environment_record
    from deixis.rl.policy import load_policy
    from deixis.sim.rewards import hold_reward

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy")
    parser.add_argument("--split", default="val360")
    parser.add_argument("--stds", default="0,0.01,0.02,0.05", help="action noise stds (normalised units)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="JSON (default: benchmarks/results/hold_under_noise_<policy>.json)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.policy)
    stds = [float(v) for v in args.stds.split(",")]
    episodes = heldout_episodes(default_dataset(progress=False), args.split)
    targets, hands = np.stack([ep.target for ep in episodes]), [ep.hand for ep in episodes]
    trained_std = float(policy.actor.log_std.exp().mean())
    print(f"{policy.name} on {args.split} ({len(episodes)} movements), the second after the asked rise; "
          f"trained at std {trained_std:g}")
    print(f"{'std':>6} | {'wrist m/s, median':>17} | {'p90':>5} | {'ray deg/s, median':>17} | {'p90':>5} | "
          f"{'angle, median':>13} | {'hold (wrist)':>12} | {'hold (ray)':>10}")
    rows = []
    for std in stds:
        m = hold_motion(policy, targets, hands, std, args.seed)
        angle = np.radians(m["angle_deg"])
        row = {"std": std, "wrist_m_s": {"median": float(np.median(m["wrist_m_s"])),
                                          "p90": float(np.percentile(m["wrist_m_s"], 90))},
               "ray_deg_s": {"median": float(np.median(m["ray_deg_s"])), "p90": float(np.percentile(m["ray_deg_s"], 90))},
               "angle_deg_median": float(np.median(m["angle_deg"])),
               "hold_wrist_mean": float(hold_reward(angle, m["wrist_m_s"], ON_TARGET_SD_DEG, WRIST_SD).mean()),
               "hold_ray_mean": float(hold_reward(angle, np.radians(m["ray_deg_s"]), ON_TARGET_SD_DEG,
                                                  np.radians(RAY_SD_DEG)).mean()),
               "n_steps": int(m["wrist_m_s"].size)}
        rows.append(row)
        print(f"{std:>6g} | {row['wrist_m_s']['median']:>17.3f} | {row['wrist_m_s']['p90']:>5.2f} | "
              f"{row['ray_deg_s']['median']:>17.1f} | {row['ray_deg_s']['p90']:>5.0f} | "
              f"{row['angle_deg_median']:>13.1f} | {row['hold_wrist_mean']:>12.3f} | {row['hold_ray_mean']:>10.3f}")
    out = Path(args.out or ROOT / f"benchmarks/results/hold_under_noise_{Path(policy.name).stem}.json")
    write_text_atomic(out, json.dumps({
        "policy": policy.name, "split": args.split, "movements": len(episodes), "trained_std": trained_std,
        "hold_s": HOLD_S, "kernels": {"on_target_sd_deg": ON_TARGET_SD_DEG, "wrist_sd_m_s": WRIST_SD,
                                      "ray_sd_deg_s": RAY_SD_DEG},
        "seed": args.seed, "rows": rows, "environment": environment_record()}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
