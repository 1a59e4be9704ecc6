"""Precision per region of the space around the character, on seeded random targets: a precision target needs
no recording, so a region's median and p90 can rest on many targets rather than on its three held-out
movements. Regions are Table I's quadrants (``quadrant``, as the 360 splits are reported) or the sphere
distribution's elevation bands per side (``band``: e.g. ``front above_50``). Per region: the pointing angle at
the policy's best moment under its own rule (also per pointing hand: a region across the midline is pointed at
by both, and a one-handed miss shows there), the share within 5 degrees, falls, and the posture at the apex
(the pelvis -> neck line's angle from vertical), beside the same posture of the recorded or generated
references of that region when they are given.

Targets: per region ``per_group`` points from ``numpy.random.default_rng([seed, k])`` for the region's index k,
drawn as the generator draws that region's targets (``synth.targets.sample_target`` for a quadrant,
``sphere_target`` for a band), so they are GENERATED targets, never recordings; the hand is the target's side's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from deixis.body import HANDS, humanoid
from deixis.errors import DeixisError
from deixis.evaluation.protocol import (EvalEpisode, Policy, apex_index, best_moment_angles, control_steps,
                                        policy_rule, robust_stats, rollout_from_rest)
from deixis.evaluation.single import DEFAULT_DURATION_S, default_hand
from deixis.pointing import ELEVATION_BANDS, QUADRANTS, SIDES, elevation_band, quadrant, side

GROUPINGS = ("quadrant", "band")
DEFAULT_PER_GROUP = 30
#: At most this many targets per region (the rollouts of all regions run as one batch).
MAX_PER_GROUP = 500
GROUP_SEED = 0
WITHIN_DEG = 5.0


def group_names(grouping: str) -> list[str]:
    if grouping == "quadrant":
        return list(QUADRANTS)
    if grouping == "band":
        return [f"{fb} {band}" for fb in SIDES for band in ELEVATION_BANDS]
    raise DeixisError(f"grouping must be one of {GROUPINGS}, got {grouping!r}")


def group_of(target: np.ndarray, grouping: str) -> str:
    """The region of ``target`` under ``grouping``."""
    target = np.asarray(target, float)
    if grouping == "quadrant":
        return quadrant(target)
    return f"{side(target)} {elevation_band(target)}"


def grouping_for(selection: str) -> str:
    """How a split is reported by region: the sphere splits by elevation band, every other by quadrant."""
    return "band" if "sphere" in selection else "quadrant"


def group_targets(grouping: str, per_group: int, seed: int = GROUP_SEED) -> list[tuple[str, np.ndarray]]:
    """(region, target) pairs: ``per_group`` seeded generated targets in every region of ``grouping``."""
    from deixis.synth import targets as tg

    if not 1 <= per_group <= MAX_PER_GROUP:
        raise DeixisError(f"--group-targets must be between 1 and {MAX_PER_GROUP} per region, got {per_group}")
    out = []
    for k, name in enumerate(group_names(grouping)):
        rng = np.random.default_rng([seed, k])
        for _ in range(per_group):
            if grouping == "quadrant":
                p = tg.sample_target(rng, name)
            else:
                fb, band = name.split(" ")
                p = tg.sphere_target(rng, band, fb)
            out.append((name, p))
    return out


def trunk_tilt_deg(body_pos: np.ndarray) -> float:
    """The pelvis -> neck line's angle from vertical (degrees) in a pose's body positions (15, 3)."""
    h = humanoid()
    v = body_pos[h.body("neck")] - body_pos[h.body("pelvis")]
    return float(np.degrees(np.arccos(np.clip(v[2] / np.linalg.norm(v), -1.0, 1.0))))


@dataclass
class GroupResult:
    """Per-region precision of one policy on generated targets, and the references' apex posture per region."""

    policy: str
    grouping: str
    per_group: int
    seed: int
    pointing_rule: str
    groups: dict[str, dict] = field(default_factory=dict)
    reference_tilt: dict[str, dict] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"policy": self.policy, "grouping": self.grouping, "targets_per_group": self.per_group,
                "seed": self.seed, "pointing_rule": self.pointing_rule,
                "targets": "GENERATED: seeded random targets per region, no recording behind them",
                "groups": self.groups, "reference_trunk_tilt_deg": self.reference_tilt}


def precision_by_group(policy: Policy, grouping: str, per_group: int = DEFAULT_PER_GROUP, seed: int = GROUP_SEED,
                       duration: float = DEFAULT_DURATION_S, references: list[EvalEpisode] | None = None,
                       nthread: int = 1) -> GroupResult:
    """Roll ``policy`` out from rest to every region's generated targets and summarise each region;
    ``references``: recorded (or generated) movements whose apex posture is summarised per region beside it."""
    pairs = group_targets(grouping, per_group, seed)
    targets = np.stack([p for _, p in pairs])
    hands = [default_hand(p) for p in targets]
    steps = control_steps(duration)
    roll = rollout_from_rest(policy, targets, hands, np.full(len(pairs), duration), np.full(len(pairs), steps),
                             nthread)
    h = humanoid()
    rule = policy_rule(policy)
    rows: dict[str, list[dict]] = {name: [] for name in group_names(grouping)}
    for i, (name, _) in enumerate(pairs):
        live = int(np.isfinite(roll.rewards[i]).sum())
        angles = best_moment_angles(roll, i, live, rule)
        apex = apex_index(roll.body_pos[i, :live, h.body(f"{hands[i]}_wrist")])
        rows[name].append({"angle_deg": angles["angle_deg"], "fell": float(roll.fell[i]), "hand": hands[i],
                           "trunk_tilt_deg": trunk_tilt_deg(roll.body_pos[i, apex])})
    result = GroupResult(policy.name, grouping, per_group, seed, rule)
    for name, group in rows.items():
        angles = [r["angle_deg"] for r in group]
        # a region that straddles the midline is pointed at by both hands; a symmetric body should read alike
        by_hand = {hand: [r["angle_deg"] for r in group if r["hand"] == hand] for hand in HANDS}
        result.groups[name] = {"angle_deg": robust_stats(angles),
                               "within_5deg": float(np.mean(np.array(angles) <= WITHIN_DEG)),
                               "fall_rate": float(np.mean([r["fell"] for r in group])),
                               "trunk_tilt_deg": robust_stats([r["trunk_tilt_deg"] for r in group]),
                               "angle_deg_by_hand": {hand: robust_stats(a) for hand, a in by_hand.items() if a}}
    if references:
        tilts: dict[str, list[float]] = {}
        for ep in references:
            pose = h.fk(*ep.reference.sample(np.arange(0.0, ep.reference.duration, 1.0 / 30.0)))
            apex = apex_index(pose.body_pos[:, h.body(f"{ep.hand}_wrist")])
            tilts.setdefault(group_of(ep.target, grouping), []).append(trunk_tilt_deg(pose.body_pos[apex]))
        result.reference_tilt = {name: robust_stats(v) for name, v in tilts.items()}
    return result


def groups_markdown(results: list[GroupResult], synthetic: bool = True) -> str:
    """One table per grouping: per region, each policy's median / p90 angle, share within 5 degrees and apex
    trunk tilt (the references' tilt beside it)."""
    if not results:
        return ""
    first = results[0]
    lines = [f"Precision per {first.grouping} on {first.per_group} GENERATED targets per region (seed {first.seed}; "
             "angle at the best moment under each policy's rule; trunk tilt: pelvis -> neck from vertical at the apex"
             + ("; references SYNTHETIC" if synthetic else "") + ")", ""]
    header = "| region | " + " | ".join(f"{r.policy}: median / p90 (°), ≤5°, tilt (°)" for r in results)
    header += " | references' tilt (°) |"
    lines += [header, "|" + "---|" * (len(results) + 2)]
    for name in group_names(first.grouping):
        cells = []
        for r in results:
            g = r.groups[name]
            cells.append(f"{g['angle_deg']['median']:.1f} / {g['angle_deg']['p90']:.1f}, {g['within_5deg']:.2f}, "
                         f"{g['trunk_tilt_deg']['median']:.1f}")
        ref = first.reference_tilt.get(name)
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {'-' if ref is None else format(ref['median'], '.1f')}"
                     + (f" (n={ref['n']})" if ref else "") + " |")
    lines += ["", "Per pointing hand (the hand on the target's side; a policy with a mirrored hand runs it as the "
                  "other's mirror image): median / p90 (°), n", "",
              "| region | " + " | ".join(f"{r.policy}: {' · '.join(HANDS)}" for r in results) + " |",
              "|" + "---|" * (len(results) + 1)]
    for name in group_names(first.grouping):
        cells = []
        for r in results:
            by_hand = r.groups[name].get("angle_deg_by_hand", {})
            cells.append(" · ".join(f"{by_hand[h]['median']:.1f} / {by_hand[h]['p90']:.1f}, {by_hand[h]['n']}"
                                    if h in by_hand else "-" for h in HANDS))
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
