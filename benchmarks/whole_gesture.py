"""Hold and retraction of a policy that sees the target's withdrawal, against the recordings.

For every movement of a held-out split, `deixis generate --hold H` toward its target (with its recorded hand):
the policy points from rest, holds H seconds after its apex, the target is withdrawn and it retracts. Measured
per movement:

- hold drift: the largest change of the pointing angle (the policy's own rule) from its value at the apex,
  through the hold (apex to withdrawal), degrees; and its signed change by the withdrawal (negative: the
  policy was still closing in on the target);
- back after: seconds from the withdrawal until the pointing wrist is within 5 cm of its rest position (None:
  not within 3 s); and how far from rest the wrist is 1.5 s after the withdrawal, and at its closest;
- retraction time: the segmenter's hold_end to end on the generated file, against the same movement's
  recorded retraction (its annotated hold_end to end).

Issue "Move like a person" asks for drift within 1 degree, back within 1.5 s, and a retraction time within 20 %
of the recordings'. Deterministic rollouts from rest, one MuJoCo thread.

    .venv/bin/python benchmarks/whole_gesture.py POLICY [--dataset synthetic:sphere] [--split val360] [--hold 1.0]
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    from deixis.body import wrist_from_rest
    from deixis.default_data import open_dataset
    from deixis.evaluation.protocol import REST_RADIUS_M, heldout_episodes, policy_rule, robust_stats
    from deixis.fileio import write_text_atomic
    from deixis.outputs.gestures import Request, generate
    from deixis.pointing import pose_pointing_angle
    from deixis.rl.policy import load_policy

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("policy")
    parser.add_argument("--dataset", default="synthetic:sphere")
    parser.add_argument("--split", default="val360")
    parser.add_argument("--hold", type=float, default=1.0)
    parser.add_argument("--out", default=None, help="JSON (default benchmarks/results/whole_gesture_<policy>.json)")
    args = parser.parse_args()

    policy = load_policy(args.policy)
    rule = policy_rule(policy)
    ds = open_dataset(args.dataset, progress=False)
    episodes = heldout_episodes(ds, args.split)
    refs = ds.selection(args.split).refs
    # a movement without an apex has nothing to hold: found first without a withdrawal, then left out (counted)
    plain = generate(policy, [Request(f"m{i:02d}", ep.target, ep.hand) for i, ep in enumerate(episodes)], 2.4)
    requests = [Request(f"m{i:02d}", ep.target, ep.hand, hold=args.hold if r.apex_s is not None else None)
                for i, (ep, r) in enumerate(zip(episodes, plain))]
    results = generate(policy, requests, 2.4)
    rows = []
    for ref, ep, res, first in zip(refs, episodes, results, plain):
        clip, meta = res.clip, res.clip.meta
        t = np.arange(clip.n_frames) / clip.fps
        angle = np.degrees(pose_pointing_angle(clip.fk(), ep.hand, ep.target, rule))
        row = {"label": ep.label, "apex_s": res.apex_s, "withdrawn_s": meta.get("withdrawn_s"), "fell": res.fell,
               "notes": res.notes}
        if first.apex_s is not None and meta.get("withdrawn_s") is not None:
            # the hold is timed from the apex of the rollout without withdrawal (generate's), which the
            # retracting file repeats up to the withdrawal; its own segmentation may place the apex elsewhere
            hold = (t >= first.apex_s - 1e-9) & (t <= meta["withdrawn_s"] + 1e-9)
            at_apex = angle[int(round(first.apex_s * clip.fps))]
            row["apex_angle_deg"] = float(at_apex)
            row["hold_drift_deg"] = float(np.abs(angle[hold] - at_apex).max())
            row["hold_change_deg"] = float(angle[hold][-1] - at_apex)  # < 0: still closing in on the target
            far = wrist_from_rest(clip.joints, ep.hand)
            back = np.flatnonzero((t > meta["withdrawn_s"]) & (far <= REST_RADIUS_M))
            row["back_after_s"] = None if not len(back) else float(t[back[0]] - meta["withdrawn_s"])
            after = t > meta["withdrawn_s"]
            row["closest_to_rest_m"] = float(far[after].min()) if after.any() else None
            due = after & (t <= meta["withdrawn_s"] + 1.5 + 1e-9)  # where the goal wants it by then
            row["from_rest_at_1_5_s_m"] = float(far[due][-1]) if due.any() else None
        phases = res.phases or {}
        if phases.get("hold_end") is not None and phases.get("end") is not None:
            row["retraction_s"] = float(phases["end"] - phases["hold_end"])
        recorded = ds.movement(ref)
        row["recorded_retraction_s"] = float(recorded.end - recorded.hold_end)
        rows.append(row)

    def stats(key):
        values = [r[key] for r in rows if r.get(key) is not None]
        return robust_stats(values) if values else None

    back = [r.get("back_after_s") for r in rows]
    summary = {
        "hold_drift_deg": stats("hold_drift_deg"),
        "hold_change_deg": stats("hold_change_deg"),
        "back_within_1_5_s": float(np.mean([b is not None and b <= 1.5 for b in back])),
        "back_after_s": stats("back_after_s"),
        "from_rest_at_1_5_s_m": stats("from_rest_at_1_5_s_m"),
        "closest_to_rest_m": stats("closest_to_rest_m"),
        "retraction_s": stats("retraction_s"),
        "recorded_retraction_s": stats("recorded_retraction_s"),
        "falls": int(sum(r["fell"] for r in rows)), "n": len(rows),
        "no_apex": int(sum(r["apex_s"] is None for r in rows)),
    }
    if summary["retraction_s"] and summary["recorded_retraction_s"]:
        summary["retraction_ratio_median"] = summary["retraction_s"]["median"] / summary["recorded_retraction_s"]["median"]
    out = Path(args.out or ROOT / "benchmarks" / "results" / f"whole_gesture_{policy.name}.json")
    data = {"policy": policy.name, "pointing_rule": rule, "dataset": ds.name, "split": args.split, "hold_s": args.hold,
            "machine": platform.processor() or platform.machine(), "summary": summary, "movements": rows}
    write_text_atomic(out, json.dumps(data, indent=1) + "\n")
    print(f"{policy.name} on {args.split} ({len(rows)} movements, --hold {args.hold:g}):")
    for key, value in summary.items():
        if isinstance(value, dict):
            print(f"  {key:>24}: median {value['median']:.3f}, p90 {value['p90']:.3f} (n={value['n']})")
        else:
            print(f"  {key:>24}: {value}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
