"""How much of the style distance is the recorded clips' lead-in of rest?

The held-out clips start 0.25 s before the segmented movement (``Dataset.movement_clip``'s ``pad``), and the
style distance (``deixis evaluate``: the mean key-body distance to the recorded movement at equal times from
the clip's start, to the evaluation horizon) compares a policy that starts moving at t = 0 with a recording
that is still at rest then. This script measures that on the recordings themselves, per held-out split:

- the onset: when the pointing wrist has moved 3 cm from where it started (``protocol.movement_onset``);
- the style distance of the recording *moved to start at once* (one frame at rest, then its frames from the
  onset on, held at its last frame), against the recording, plainly and from the onsets
  (``protocol.aligned_style_distance``): what a policy that reproduced the recorded movement exactly, but
  without the wait, would score. From the onsets it is 0 by construction, which checks the alignment.
- on the 360-degree splits, the same per quadrant of Table I, and how many quadrants that exact-but-prompt
  movement keeps within issue 14's 8 cm (``--goal-cm``): what a policy without a clock would score there
  if it moved exactly as recorded.

The horizon is the default "peak" one under each split's rule (the forearm rule on the front splits, the
eye-fingertip rule on the 360-degree ones, the rules of amp-fr and anywhere). No simulation; seconds.

    .venv/bin/python benchmarks/style_lead_in.py [--splits test,val,test360,val360] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RULE = {"test": "forearm", "val": "forearm", "test360": "eye_fingertip", "val360": "eye_fingertip"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--splits", default="test,val,test360,val360")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "style_lead_in.json"))
    parser.add_argument("--goal-cm", type=float, default=8.0, help="per-quadrant style goal (issue 14: 8 cm)")
    args = parser.parse_args()

    from deixis.body import KEY_BODIES, humanoid
    from deixis.default_data import default_dataset
    from deixis.fileio import write_text_atomic
    from deixis.evaluation.protocol import (CONTROL_HZ, aligned_style_distance, heldout_episodes,
                                            movement_onset, space_summary, spans_space)

    h = humanoid()
    key = [h.body(name) for name in KEY_BODIES]
    ds = default_dataset()
    rows = {}
    print(f"{'split':8s} {'n':>3s} {'onset s (median, min-max)':>27s} {'moved to start at once: plain':>31s} "
          f"{'from the onsets':>16s}")
    for split in [s.strip() for s in args.splits.split(",") if s.strip()]:
        onsets, plain, aligned = [], [], []
        episodes = heldout_episodes(ds, split)
        for ep in episodes:
            live = ep.steps("peak", 1.0 / CONTROL_HZ, RULE.get(split, "forearm")) + 1
            frames = int(np.floor(ep.duration * CONTROL_HZ + 1e-9)) + 1
            body = h.fk(*ep.reference.sample(np.arange(frames) / CONTROL_HZ)).body_pos
            onset = movement_onset(body[:, h.body(f"{ep.hand}_wrist")])
            ref = body[:live][:, key]
            # at rest for one frame, then the recording from its onset on (held at its last frame)
            at_once = body[np.minimum(np.concatenate([[0], np.arange(live - 1) + onset]), frames - 1)][:, key]
            onsets.append(onset / CONTROL_HZ)
            plain.append(float(np.linalg.norm(at_once - ref, axis=-1).mean()))
            wrist = key.index(h.body(f"{ep.hand}_wrist"))
            aligned.append(aligned_style_distance(at_once, ref, movement_onset(at_once[:, wrist]),
                                                  movement_onset(ref[:, wrist])))
        rows[split] = {"n": len(onsets), "onset_s": {"median": float(np.median(onsets)), "min": min(onsets),
                                                      "max": max(onsets)},
                       "at_once_style_distance_m": float(np.mean(plain)),
                       "at_once_style_distance_aligned_m": float(np.mean(aligned))}
        if spans_space(episodes):  # grouped as `deixis evaluate` groups its per-quadrant style distance
            by_quadrant = space_summary([{"imitation_error_m": d} for d in plain], episodes)["per_quadrant"]
            per_quadrant = {q: stats["style_distance_m"]["mean"] for q, stats in by_quadrant.items()}
            rows[split]["at_once_style_distance_m_per_quadrant"] = per_quadrant
            rows[split]["quadrants_within_goal"] = sum(d <= args.goal_cm / 100 for d in per_quadrant.values())
        r = rows[split]
        print(f"{split:8s} {r['n']:3d} {r['onset_s']['median']:10.2f} ({r['onset_s']['min']:.2f}-"
              f"{r['onset_s']['max']:.2f}){'':8s} {100 * r['at_once_style_distance_m']:27.1f} cm "
              f"{100 * r['at_once_style_distance_aligned_m']:13.1f} cm")
        for q, d in r.get("at_once_style_distance_m_per_quadrant", {}).items():
            print(f"  {q:20s} {100 * d:47.1f} cm{'  over the goal' if d > args.goal_cm / 100 else ''}")
        if "quadrants_within_goal" in r:
            print(f"  quadrants within {args.goal_cm:g} cm: {r['quadrants_within_goal']} of "
                  f"{len(r['at_once_style_distance_m_per_quadrant'])}")
    out = {"benchmark": "style_lead_in", "onset_travel_m": 0.03, "horizon": "peak", "rules": RULE,
           "goal_cm": args.goal_cm,
           "splits": rows, "machine": {"python": platform.python_version()}}
    write_text_atomic(args.out, json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
