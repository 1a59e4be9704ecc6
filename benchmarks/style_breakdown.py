"""Where a policy's style distance from the onsets comes from: per recorded movement of a split, the distance that
``deixis evaluate`` reports (key bodies, each movement from its own onset), the same distance over the last
``--hold-steps`` control steps alone (the pose it points in, not how it got there), each key body's share of that
pose distance, and at the end the trunk's turn (the shoulder line's yaw) and the pointing elbow's bend, of policy
and reference. Prints the movements ordered by distance and a summary, and writes JSON.

    .venv/bin/python benchmarks/style_breakdown.py [POLICY] [--dataset synthetic:sphere] [--split test_sphere]
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def shoulder_yaw_deg(body_pos: np.ndarray, h) -> float:
    """The trunk's turn about the vertical (degrees, 0 = facing +x): the yaw of the right-to-left shoulder line."""
    line = body_pos[h.body("left_shoulder")] - body_pos[h.body("right_shoulder")]
    return float(np.degrees(np.arctan2(-line[0], line[1])))


def breakdown(policy, episodes, hold_steps: int) -> list[dict]:
    from deixis.body import KEY_BODIES, humanoid
    from deixis.evaluation.protocol import aligned_style_distance, movement_onset, rollout_episodes
    from deixis.synth.targets import rest_eye

    roll, _ = rollout_episodes(policy, episodes)
    dt = roll.dt
    h = humanoid()
    key = [h.body(name) for name in KEY_BODIES]
    eye = rest_eye()
    rows = []
    for i, ep in enumerate(episodes):
        live = int(np.isfinite(roll.rewards[i]).sum())
        ref_pose = ep.reference.sample(np.arange(live) * dt)
        ref_body = h.fk(*ref_pose).body_pos
        elbow = h.joint_index[f"{ep.hand}_elbow"]
        sim_body = roll.body_pos[i, :live]
        wrist = h.body(f"{ep.hand}_wrist")
        distance = aligned_style_distance(sim_body[:, key], ref_body[:, key], movement_onset(sim_body[:, wrist]),
                                          movement_onset(ref_body[:, wrist]))
        tail = slice(max(live - hold_steps, 0), live)
        per_body = np.linalg.norm(sim_body[tail][:, key] - ref_body[tail][:, key], axis=-1).mean(axis=0)
        to_target = ep.target - eye
        rows.append({"movement": ep.label, "hand": ep.hand,
                     "azimuth_deg": float(np.degrees(np.arctan2(to_target[1], to_target[0]))),
                     "elevation_deg": float(np.degrees(np.arctan2(to_target[2], np.hypot(*to_target[:2])))),
                     "style_distance_aligned_m": distance, "pose_distance_m": float(per_body.mean()),
                     "pose_distance_by_body_m": dict(zip(KEY_BODIES, map(float, per_body))),
                     "trunk_yaw_deg": shoulder_yaw_deg(sim_body[-1], h),
                     "reference_trunk_yaw_deg": shoulder_yaw_deg(ref_body[-1], h),
                     "elbow_deg": float(np.degrees(roll.qpos[i, live - 1, 7 + elbow])),
                     "reference_elbow_deg": float(np.degrees(ref_pose[2][-1, elbow])), "fell": bool(roll.fell[i])})
    return rows


def main() -> None:
    from deixis.default_data import open_dataset
    from deixis.evaluation.protocol import heldout_episodes
    from deixis.fileio import write_text_atomic
    from deixis.provenance import environment_record
    from deixis.rl.policy import DEFAULT_POLICY, load_policy

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", nargs="?", default=DEFAULT_POLICY)
    parser.add_argument("--dataset", default="synthetic:sphere")
    parser.add_argument("--split", default="test_sphere")
    parser.add_argument("--hold-steps", type=int, default=10, help="control steps at the end read as the pose")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    policy = load_policy(args.policy)
    rows = breakdown(policy, heldout_episodes(open_dataset(args.dataset), args.split), args.hold_steps)
    rows.sort(key=lambda r: -r["style_distance_aligned_m"])
    print(f"| movement | hand | azimuth, elevation (°) | from the onsets (cm) | pose at the end (cm) | "
          f"largest body (cm) | trunk yaw: policy / reference (°) | elbow: policy / reference (°) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        body, value = max(r["pose_distance_by_body_m"].items(), key=lambda kv: kv[1])
        print(f"| {r['movement']} | {r['hand']} | {r['azimuth_deg']:.0f}, {r['elevation_deg']:.0f} | "
              f"{100 * r['style_distance_aligned_m']:.1f} | {100 * r['pose_distance_m']:.1f} | {body} "
              f"{100 * value:.0f} | {r['trunk_yaw_deg']:.0f} / {r['reference_trunk_yaw_deg']:.0f} | "
              f"{r['elbow_deg']:.0f} / {r['reference_elbow_deg']:.0f} |")
    distance = np.array([r["style_distance_aligned_m"] for r in rows])
    pose = np.array([r["pose_distance_m"] for r in rows])
    under = np.array([abs(r["trunk_yaw_deg"]) < abs(r["reference_trunk_yaw_deg"]) for r in rows])
    summary = {"n": len(rows), "style_distance_aligned_m": float(distance.mean()),
               "pose_distance_m": float(pose.mean()),
               "trunk_turned_less_than_reference": int(under.sum()),
               "trunk_yaw_gap_deg_median": float(np.median([abs(r["reference_trunk_yaw_deg"]) - abs(r["trunk_yaw_deg"])
                                                           for r in rows])),
               "elbow_bent_more_than_reference": int(sum(r["elbow_deg"] > r["reference_elbow_deg"] for r in rows)),
               "elbow_deg_mean": float(np.mean([r["elbow_deg"] for r in rows])),
               "reference_elbow_deg_mean": float(np.mean([r["reference_elbow_deg"] for r in rows])),
               "style_distance_aligned_m_without_worst_4": float(np.sort(distance)[:-4].mean())}
    print(f"\n{policy.name} on {args.split} (n = {len(rows)}): {100 * summary['style_distance_aligned_m']:.1f} cm from the "
          f"onsets, {100 * summary['pose_distance_m']:.1f} cm in the pose at the end; the trunk turned less than the "
          f"reference's in {summary['trunk_turned_less_than_reference']} of {len(rows)} (median gap "
          f"{summary['trunk_yaw_gap_deg_median']:.0f}°); the elbow bent more in {summary['elbow_bent_more_than_reference']} "
          f"({summary['elbow_deg_mean']:.0f}° against {summary['reference_elbow_deg_mean']:.0f}° on average); without the 4 "
          f"farthest movements "
          f"{100 * summary['style_distance_aligned_m_without_worst_4']:.1f} cm")
    out = Path(args.out or ROOT / f"benchmarks/results/style_breakdown_{policy.name}_{args.split}.json")
    write_text_atomic(out, json.dumps({"policy": policy.name, "dataset": args.dataset, "split": args.split,
                                       "hold_steps": args.hold_steps, "summary": summary, "movements": rows,
                                       "environment": environment_record()}, indent=1) + "\n")
    print(f"wrote {out.relative_to(ROOT) if out.is_relative_to(ROOT) else out}")


if __name__ == "__main__":
    main()
