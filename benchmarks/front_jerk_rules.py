"""Is `anywhere` rougher than amp-fr on the front, or only measured differently?

Tables III-IV score each policy's reward-curve jerk (jerk_r) under its own pointing rule, to the horizon of the
recorded peak under that rule: amp-fr under the forearm rule (the paper's), `anywhere` under the eye-fingertip
rule, whose recorded peak comes later. Issue 14 asks `anywhere` to be at least as smooth as amp-fr there. This
script puts the policies and the recordings on the same measures, on the front `test` split:

- jerk_r of the paper's pointing reward under each rule, every one of them cut at the same horizon (that rule's
  recorded peak, as the tables do), so the two policies and the recordings are read alike;
- a rule-free one: the mean norm of the pointing wrist's third derivative (m/s^3) up to the movement's end.

Deterministic rollouts from rest, one MuJoCo thread; about a minute.

    .venv/bin/python benchmarks/front_jerk_rules.py [--policies amp-fr,anywhere] [--split test] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def third_derivative_norm(path: np.ndarray, dt: float) -> float:
    """Mean norm of the third finite difference of a (T, 3) path, divided by dt^3."""
    return float(np.linalg.norm(np.diff(path, n=3, axis=0), axis=-1).mean() / dt**3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policies", default="amp-fr,anywhere")
    parser.add_argument("--split", default="test")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "front_jerk_rules.json"))
    args = parser.parse_args()

    import torch

    torch.set_num_threads(1)
    from deixis.body import humanoid
    from deixis.default_data import default_dataset
    from deixis.fileio import write_text_atomic
    from deixis.evaluation.metrics import curve_metrics
    from deixis.evaluation.protocol import (CONTROL_HZ, heldout_episodes, policy_rule, reference_reward_curves,
                                            rollout_from_rest)
    from deixis.pointing import RULES, pointing_reward
    from deixis.rl.policy import load_policy
    from deixis.stats import robust_stats

    dt = 1.0 / CONTROL_HZ
    h = humanoid()
    episodes = heldout_episodes(default_dataset(), args.split)
    peak_steps = {rule: [ep.steps("peak", dt, rule) for ep in episodes] for rule in RULES}
    full_steps = np.array([ep.steps("full", dt) for ep in episodes])

    def jerk_to(curve: np.ndarray, steps: int) -> float:
        cut = curve[: steps + 1]
        # a curve cut short by a fall keeps its third derivative defined, as Tables III-IV do
        return curve_metrics(np.pad(cut, (0, max(0, 4 - len(cut))), mode="edge"), dt)["jerk_r"]

    def measures(reward_by_rule, wrist_paths) -> dict:
        row = {f"jerk_r_{rule}": robust_stats([jerk_to(c, n) for c, n in zip(reward_by_rule[rule], peak_steps[rule])])
               for rule in RULES}
        row["wrist_jerk_m_s3"] = robust_stats([third_derivative_norm(p, dt) for p in wrist_paths])
        return row

    rows = {}
    recorded = [reference_reward_curves(ep.reference, ep.hand, ep.target, dt) for ep in episodes]
    wrists = []
    for ep, steps in zip(episodes, full_steps):
        body = h.fk(*ep.reference.sample(np.arange(steps + 1) * dt)).body_pos
        wrists.append(body[:, h.body(f"{ep.hand}_wrist")])
    rows["recordings"] = measures({rule: [c[rule] for c in recorded] for rule in RULES}, wrists)
    rows["recordings"]["own_rule"] = None

    for name in [p.strip() for p in args.policies.split(",") if p.strip()]:
        policy = load_policy(name)
        roll = rollout_from_rest(policy, np.stack([ep.target for ep in episodes]), [ep.hand for ep in episodes],
                                 np.array([ep.duration for ep in episodes]), full_steps)
        if roll.fell.any():
            print(f"note: {name} fell in {int(roll.fell.sum())} of {len(episodes)} episodes; curves end there")
        by_rule = {rule: [pointing_reward(a[np.isfinite(a)]) for a in roll.rule_angles[rule]] for rule in RULES}
        paths = [roll.body_pos[i, : full_steps[i] + 1, h.body(f"{ep.hand}_wrist")] for i, ep in enumerate(episodes)]
        rows[name] = measures(by_rule, paths)
        rows[name]["own_rule"] = policy_rule(policy)

    print(f"{args.split}: {len(episodes)} movements; jerk_r (r/s^3) of the paper's reward under each rule, cut at "
          f"that rule's recorded peak; wrist jerk (m/s^3) to the movement's end; mean ± sd")
    print(f"{'':12s} {'own rule':>14s} {'jerk_r forearm':>18s} {'jerk_r eye-fingertip':>22s} {'wrist jerk':>16s}")
    for name, row in rows.items():
        cells = [f"{row[k]['mean']:.1f} ± {row[k]['sd']:.1f}" for k in
                 ("jerk_r_forearm", "jerk_r_eye_fingertip", "wrist_jerk_m_s3")]
        print(f"{name:12s} {row['own_rule'] or '':>14s} {cells[0]:>18s} {cells[1]:>22s} {cells[2]:>16s}")
    out = {"benchmark": "front_jerk_rules", "split": args.split, "n": len(episodes), "rows": rows,
           "machine": {"python": platform.python_version()}}
    write_text_atomic(args.out, json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
