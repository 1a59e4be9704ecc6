"""Can a policy be given a person's tempo from outside? Its goal is moved from where its finger points at rest to
the target along a timed path, and its kinematics are read as `deixis evaluate --kinematics` reads them.

The path: the direction from the eye turns from the rest fingertip's to the target's (a great circle) with a
Beta(a, b) cumulative profile over T seconds, at the target's distance; a = b = 3 is a minimum-jerk-like stroke,
b > a peaks early (the recordings' stroke peaks at about half its rise). T = 0 is the plain policy (the target
shown at once). Each row: the segmenter's rise (apex after corrections, Table II's), the stroke (to 5 % of the
peak speed), the mean peak wrist speed and when the speed peaks within the rise, on the held-out split's
targets, against the recordings of the same movements. Deterministic rollouts, one MuJoCo and one torch thread.

    .venv/bin/python benchmarks/scheduled_goal.py [POLICY] [--split test] [--schedules 0:3:3,0.6:3:4.13,0.9:3:4.13]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("rise_time_s", "stroke_time_s", "peak_speed_m_s", "peak_fraction")


def main() -> None:
    import torch
    from scipy.special import betainc

    from deixis.body import humanoid
    from deixis.default_data import default_dataset
    from deixis.evaluation.kinematics import clip_kinematics, recordings_kinematics
    from deixis.evaluation.protocol import control_steps, heldout_episodes, policy_env, qpos_clip, reset_at_rest
    from deixis.fileio import write_text_atomic
    from deixis.rl.policy import load_policy

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy", nargs="?", default="anywhere")
    parser.add_argument("--split", default="test")
    parser.add_argument("--schedules", default="0:3:3,0.6:3:4.13,0.9:3:4.13,0.9:4:3,1.2:3:3",
                        help="T:a:b,... (T seconds, Beta(a, b) profile; T 0: the target at once)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/scheduled_goal.json"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    h = humanoid()
    policy = load_policy(args.policy)
    episodes = heldout_episodes(default_dataset(progress=False), args.split)
    targets = np.stack([ep.target for ep in episodes])
    hands = [ep.hand for ep in episodes]
    durations = np.array([ep.duration for ep in episodes])
    steps = np.array([control_steps(d) for d in durations])

    def stats(rows):
        out = {}
        for key in KEYS:
            v = np.array([r[key] for r in rows if r and r.get(key) is not None], float)
            out[key] = {"median": float(np.median(v)), "mean": float(v.mean()), "n": int(len(v))}
        return out

    def rollout(T: float, a: float, b: float):
        n = len(episodes)
        env = policy_env(policy, n)
        obs, _ = reset_at_rest(env, targets, hands, durations)
        eye = env.physics.site_pos[:, h.site("eye")].copy()
        tip = np.array([env.physics.site_pos[i, h.site(f"{hand}_fingertip")] for i, hand in enumerate(hands)])
        start = (tip - eye) / np.linalg.norm(tip - eye, axis=1, keepdims=True)
        reach = np.linalg.norm(targets - eye, axis=1)
        end = (targets - eye) / reach[:, None]
        turn = np.arccos(np.clip((start * end).sum(1), -1, 1))
        qpos = np.zeros((n, steps.max() + 1, env.physics.model.nq))
        qpos[:, 0] = env.physics.qpos
        for t in range(steps.max()):
            if T > 0:
                s = betainc(a, b, min(1.0, (t + 1) / 30.0 / T))
                way = (np.sin((1 - s) * turn)[:, None] * start + np.sin(s * turn)[:, None] * end) / np.sin(turn)[:, None]
                obs = env.set_goal(eye + way * reach[:, None])
            obs, *_ = env.step(policy.act(obs, deterministic=True))
            qpos[:, t + 1] = env.physics.qpos
        env.close()
        return [clip_kinematics(qpos_clip(qpos[i, : steps[i] + 1]), hands[i])[0] for i in range(n)]

    recorded = stats(recordings_kinematics(episodes, "recordings").rows)
    rows = [{"schedule": "recordings", **recorded}]
    for item in args.schedules.split(","):
        T, a, b = (float(v) for v in item.split(":"))
        rows.append({"schedule": {"T_s": T, "a": a, "b": b}, **stats(rollout(T, a, b))})
    print(f"{policy.name} on {args.split} ({len(episodes)} movements): goal moved on a timed path")
    print("| schedule | rise (s), median | stroke (s), median | peak speed (m/s), mean | peak at (of rise), mean |")
    print("|---|---|---|---|---|")
    for row in rows:
        s = row["schedule"]
        label = s if isinstance(s, str) else ("target at once" if s["T_s"] == 0 else
                                               f"T {s['T_s']:g} s, Beta({s['a']:g}, {s['b']:g})")
        print(f"| {label} | {row['rise_time_s']['median']:.2f} | {row['stroke_time_s']['median']:.2f} | "
              f"{row['peak_speed_m_s']['mean']:.2f} | {row['peak_fraction']['mean']:.2f} |")
    write_text_atomic(args.out, json.dumps({"policy": policy.name, "split": args.split, "rows": rows}, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
