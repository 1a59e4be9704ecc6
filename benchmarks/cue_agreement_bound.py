"""How close can this body bring its arm line and its eye line onto one target? The bound behind issue
"Legible to every observer"'s cue-agreement goal (median arm-to-eye-line angle at most 5 degrees).

For region targets (the referential evaluation's own: ``referential_targets`` with no recorded episodes, seed
``--seed``), minimise over joint angles within the humanoid's ranges the larger of the two lines' angles to the
target, each read from the fingertip as ``evaluation.referential.cue_angles_deg`` reads them (arm line:
shoulder -> fingertip, without the observers' vertical bias; eye line: eye -> fingertip). Twice: with only the
pointing arm free (chest and neck at rest, as people point), and with the chest, neck and arm free (the head may
lean onto the arm and sight along it). Nelder-Mead from the rest pose and 6 seeded random starts, per target.
Prints a table and writes JSON (default benchmarks/results/cue_agreement_bound.json).

    .venv/bin/python benchmarks/cue_agreement_bound.py [--targets 16] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

ROOT = Path(__file__).resolve().parents[1]
ARM = ["shoulder_x", "shoulder_y", "shoulder_z", "elbow"]
TRUNK = ["chest_x", "chest_y", "chest_z", "neck_x", "neck_y", "neck_z"]


def best_pose(h, target: np.ndarray, hand: str, free: list[str], starts: int, seed: int) -> tuple[dict, dict]:
    """The cue angles (degrees) of the pose, with only ``free`` joints moved from rest, that minimises the larger
    line-to-target angle, and those joints' angles (degrees)."""
    from deixis.evaluation.referential import cue_angles_deg

    idx = np.array([h.joint(n) for n in free])
    lo, hi = h.joint_ranges[idx, 0], h.joint_ranges[idx, 1]
    root_pos, root_quat = h.standing_root()
    rest = h.rest_pose()

    def cues(x):
        joints = rest.copy()
        joints[idx] = np.clip(x, lo, hi)
        pose = h.fk(root_pos, root_quat, joints[None])
        return {k: float(v[0]) for k, v in cue_angles_deg(pose, [hand], target[None]).items()}

    def larger(x):
        c = cues(x)
        return max(c["arm_target_deg"], c["eye_target_deg"])

    rng = np.random.default_rng(seed)
    tries = [rest[idx], *(rng.uniform(lo, hi) for _ in range(starts))]
    found = min((minimize(larger, x0, method="Nelder-Mead", options={"maxiter": 4000, "xatol": 1e-4, "fatol": 1e-4})
                 for x0 in tries), key=lambda r: r.fun)
    x = np.clip(found.x, lo, hi)
    return cues(x), {name: round(float(np.degrees(v)), 1) for name, v in zip(free, x)}


def main() -> None:
    from deixis.body import humanoid
    from deixis.evaluation.referential import referential_targets
    from deixis.fileio import write_text_atomic
    from deixis.provenance import environment_record

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--starts", type=int, default=6)
    parser.add_argument("--out", default=str(ROOT / "benchmarks/results/cue_agreement_bound.json"))
    args = parser.parse_args()
    h = humanoid()
    targets = referential_targets([], args.targets, seed=args.seed)
    rows = {}
    for label, trunk in (("arm only", []), ("chest, neck and arm", TRUNK)):
        per_target = []
        for k, t in enumerate(targets):
            free = trunk + [f"{t.hand}_{j}" for j in ARM]
            cue, joints = best_pose(h, t.target, t.hand, free, args.starts, args.seed + k)
            per_target.append({"target": [round(float(v), 3) for v in t.target], "hand": t.hand, **cue,
                               "joints_deg": joints})
        larger = np.array([max(p["arm_target_deg"], p["eye_target_deg"]) for p in per_target])
        between = np.array([p["arm_eye_deg"] for p in per_target])
        rows[label] = {"larger_line_to_target_deg": {"median": round(float(np.median(larger)), 2),
                                                     "p90": round(float(np.percentile(larger, 90)), 2),
                                                     "max": round(float(larger.max()), 2)},
                       "arm_eye_deg": {"median": round(float(np.median(between)), 2),
                                       "p90": round(float(np.percentile(between, 90)), 2)},
                       "within_5_deg": round(float(np.mean(larger <= 5.0)), 3), "targets": per_target}
    print(f"| joints free | both lines' larger angle to the target, median [p90] | arm line to eye line, median "
          f"[p90] | targets with both within 5° |")
    print("| --- | --- | --- | --- |")
    for label, r in rows.items():
        a, b = r["larger_line_to_target_deg"], r["arm_eye_deg"]
        print(f"| {label} | {a['median']:.1f}° [{a['p90']:.1f}°] | {b['median']:.1f}° [{b['p90']:.1f}°] | "
              f"{100 * r['within_5_deg']:.0f} % of {len(targets)} |")
    write_text_atomic(args.out, json.dumps({"targets": len(targets), "seed": args.seed, "starts": args.starts,
                                            "results": rows, "environment": environment_record()}, indent=2))


if __name__ == "__main__":
    main()
