"""Where a policy can point: a grid of targets around the character (azimuth x height x distance), each
rolled out from rest with the hand on its side, and the angle at the best moment under the policy's own rule.

Azimuth 0 is straight ahead (+x), 90 degrees the character's left (+y); heights are above the floor. Each target
is also placed against the style prior's support: whether its elevation from the rest eye lies within the
elevations of the targets of the policy's reference clips (its policy file lists them), since a policy imitating
recordings that never point up has seen no arm raised to do so."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deixis.body import humanoid
from deixis.evaluation.protocol import Policy, control_steps, policy_rule, rollout_from_rest, train_targets
from deixis.evaluation.single import DEFAULT_DURATION_S, default_hand
from deixis.fileio import atomic_path, atomic_paths
from deixis.parallel import each
from deixis.pointing import elevation_deg

AZIMUTH_STEP_DEG = 15.0
HEIGHTS_M = (0.5, 1.3, 2.2)
DISTANCES_M = (0.7, 2.0, 4.0)
#: The sweep's headline: the fraction of grid targets within this angle, over azimuths within +-WITHIN_AZIMUTH.
WITHIN_DEG = 5.0
WITHIN_AZIMUTH_DEG = 150.0
#: Grid targets per Ray task of ``sweep(..., ray_address=...)`` (the default grid: 8 tasks).
RAY_CHUNK = 27
#: The figure's colour bands (degrees): the headline's 5 degrees is one of their edges.
ANGLE_BANDS_DEG = (0.0, 2.0, 5.0, 10.0, 20.0, 45.0, 90.0, 180.0)
#: An ankle that moved further than this on the floor took a step (amp-fr, feet planted, sways at most 2.5 cm).
STEP_M = 0.05


@dataclass
class Sweep:
    policy: str
    rule: str
    # per target: azimuth_deg, height_m, distance_m, target, hand, angle_deg, fell, foot_travel_m, turn_deg,
    # elevation_deg, within_recorded_elevations (None when the policy file lists no reference targets)
    targets: list[dict]
    within: float  # fraction of targets with |azimuth| <= WITHIN_AZIMUTH_DEG and angle <= WITHIN_DEG
    recorded_elevations_deg: list[float] | None = None  # [lowest, highest] of the reference clips' targets

    @property
    def within_all(self) -> float:
        """Fraction of all the grid's targets (every azimuth, behind included) within WITHIN_DEG."""
        return float(np.mean([r["angle_deg"] <= WITHIN_DEG for r in self.targets]))

    def within_by_support(self) -> dict | None:
        """The headline fraction split by whether the target's elevation lies within the recorded ones."""
        if self.recorded_elevations_deg is None:
            return None
        inside = [r for r in self.targets if abs(r["azimuth_deg"]) <= WITHIN_AZIMUTH_DEG]
        out = {}
        for key, flag in (("inside", True), ("outside", False)):
            part = [r["angle_deg"] <= WITHIN_DEG for r in inside if r["within_recorded_elevations"] == flag]
            out[key] = {"n": len(part), "fraction": float(np.mean(part)) if part else None}
        return out

    def to_dict(self, grid: dict) -> dict:
        return {"policy": self.policy, "pointing_rule": self.rule, "duration_s": DEFAULT_DURATION_S, "grid": grid,
                f"fraction_within_{WITHIN_DEG:g}_deg": self.within,
                "fraction_within": {"angle_deg": WITHIN_DEG, "azimuth_within_deg": WITHIN_AZIMUTH_DEG,
                                    "fraction": self.within, "fraction_all_azimuths": self.within_all,
                                    "by_recorded_elevations": self.within_by_support()},
                "recorded_elevations_deg": self.recorded_elevations_deg,
                "elevation_note": "elevation_deg: from the rest pose's eye, + up; recorded_elevations_deg: the "
                                  "lowest and highest of the policy's reference clips' targets (its train_targets)",
                "targets": self.targets}


def grid_targets(azimuth_step: float = AZIMUTH_STEP_DEG, heights=HEIGHTS_M, distances=DISTANCES_M) -> list[tuple]:
    """(azimuth_deg, height_m, distance_m, xyz) of every grid target; azimuths in (-180, 180]."""
    n = max(1, int(round(360.0 / azimuth_step)))
    azimuths = [((i * azimuth_step + 180.0) % 360.0) - 180.0 for i in range(n)]
    azimuths = [180.0 if a == -180.0 else a for a in azimuths]
    out = []
    for h in heights:
        for d in distances:
            for a in azimuths:
                rad = np.radians(a)
                out.append((float(a), float(h), float(d), np.array([d * np.cos(rad), d * np.sin(rad), h])))
    return out


def recorded_elevations(policy: Policy) -> list[float] | None:
    """[lowest, highest] elevation of the targets of the policy's reference clips (``meta["train_targets"]``),
    or None when its file lists none."""
    train = train_targets(policy)
    if len(train) == 0:
        return None
    el = elevation_deg(train)
    return [round(float(el.min()), 2), round(float(el.max()), 2)]


def sweep(policy: Policy, azimuth_step: float = AZIMUTH_STEP_DEG, heights=HEIGHTS_M, distances=DISTANCES_M,
          duration: float = DEFAULT_DURATION_S, progress=None, ray_address: str | None = None) -> Sweep:
    """``policy`` from rest toward every grid target: one batched rollout here, or (``ray_address``; ``""`` a
    local cluster) Ray tasks of ``RAY_CHUNK`` targets each. The envs of a batch are independent, so the
    numbers are the same either way."""
    grid = grid_targets(azimuth_step, heights, distances)
    targets = np.stack([g[3] for g in grid])
    hands = [default_hand(t) for t in targets]
    rule = policy_rule(policy)
    chunks = [slice(0, len(grid))] if ray_address is None else [
        slice(i, min(i + RAY_CHUNK, len(grid))) for i in range(0, len(grid), RAY_CHUNK)]
    if progress:
        how = "one batched rollout" if ray_address is None else f"{len(chunks)} Ray tasks"
        progress(f"sweeping {policy.name} over {len(grid)} targets ({duration:g} s each, {how}, rule {rule})")

    def measure(part: slice) -> tuple[np.ndarray, ...]:
        n = part.stop - part.start
        roll = rollout_from_rest(policy, targets[part], hands[part], np.full(n, duration),
                                 np.full(n, control_steps(duration)))
        return (np.degrees(np.nanmin(roll.rule_angles[rule], axis=1)), roll.fell, *body_motion(roll.body_pos))

    measured = each(measure, chunks, ray_address, "sweep targets", [f"{c.start}-{c.stop - 1}" for c in chunks])
    angles, falls, travel, turn = (np.concatenate(column) for column in zip(*measured))
    support = recorded_elevations(policy)
    elevation = elevation_deg(targets)
    rows = [{"azimuth_deg": a, "height_m": h, "distance_m": d, "target": [float(v) for v in xyz], "hand": hand,
             "angle_deg": float(angle), "fell": bool(fell), "foot_travel_m": round(float(f), 4),
             "turn_deg": round(float(t), 2), "elevation_deg": round(float(el), 2),
             "within_recorded_elevations": None if support is None else bool(support[0] <= el <= support[1])}
            for (a, h, d, xyz), hand, angle, fell, f, t, el in zip(grid, hands, angles, falls, travel, turn,
                                                                    elevation)]
    inside = [r for r in rows if abs(r["azimuth_deg"]) <= WITHIN_AZIMUTH_DEG]
    within = float(np.mean([r["angle_deg"] <= WITHIN_DEG for r in inside])) if inside else float("nan")
    return Sweep(policy.name, rule, rows, within, support)


def body_motion(body_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per episode of a rollout's body positions (N, T+1, 15, 3): how far either ankle moved on the floor
    from where it stood (m, the largest over the episode: did it step?), and how far the pelvis turned
    about the vertical by the episode's end (degrees, + = to its left), judged by the hip-to-hip line."""
    h = humanoid()
    ankles = [h.body(f"{side}_ankle") for side in ("right", "left")]
    feet = body_pos[:, :, ankles, :2]
    travel = np.linalg.norm(feet - feet[:, :1], axis=-1).max(axis=(1, 2))
    hips = body_pos[:, :, h.body("left_hip"), :2] - body_pos[:, :, h.body("right_hip"), :2]
    yaw = np.arctan2(hips[..., 1], hips[..., 0])
    turn = np.degrees(np.angle(np.exp(1j * (yaw[:, -1] - yaw[:, 0]))))
    return travel, turn


def plot_sweep(result: Sweep, path: Path) -> Path:
    """Polar heat map of the angle error: one panel per height; radius = distance, angle = azimuth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm

    rows = result.targets
    heights = sorted({r["height_m"] for r in rows})
    distances = sorted({r["distance_m"] for r in rows})
    azimuths = sorted({r["azimuth_deg"] for r in rows})
    step = np.radians(360.0 / len(azimuths))
    # ring edges half way between distances
    d = np.array(distances)
    mids = (d[1:] + d[:-1]) / 2 if len(d) > 1 else np.array([])
    lo = np.concatenate([[max(0.0, d[0] - (mids[0] - d[0] if len(mids) else 0.5))], mids])
    hi = np.concatenate([mids, [d[-1] + (d[-1] - mids[-1] if len(mids) else 0.5)]])
    # Bands rather than a continuous scale from 0 to 90: the headline's 5 degrees must be told apart from 10.
    norm = BoundaryNorm(ANGLE_BANDS_DEG, 256)
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(1, len(heights), figsize=(4.6 * len(heights), 4.8), subplot_kw={"projection": "polar"},
                             squeeze=False)
    for ax, h in zip(axes[0], heights):
        for r in rows:
            if r["height_m"] != h:
                continue
            k = distances.index(r["distance_m"])
            ax.bar(np.radians(r["azimuth_deg"]), hi[k] - lo[k], width=step, bottom=lo[k],
                   color=cmap(norm(min(r["angle_deg"], ANGLE_BANDS_DEG[-1] - 1e-6))), edgecolor="white",
                   linewidth=0.4)
            if r["fell"]:
                ax.plot(np.radians(r["azimuth_deg"]), (lo[k] + hi[k]) / 2, "x", color="red", markersize=4)
            elif r.get("within_recorded_elevations") is False:
                ax.plot(np.radians(r["azimuth_deg"]), (lo[k] + hi[k]) / 2, ".", color="white", markersize=3)
        ax.set_theta_zero_location("N")  # ahead is up; +azimuth (the character's left) counter-clockwise
        ax.set_theta_direction(1)
        ax.set_thetagrids(range(0, 360, 45), [f"{((a + 180) % 360) - 180:g}°" for a in range(0, 360, 45)], fontsize=8)
        ax.set_rticks(distances)
        ax.set_yticklabels([f"{v:g} m" for v in distances], fontsize=7)
        ax.set_ylim(0, hi[-1])
        ax.set_title(f"height {h:g} m", fontsize=10)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes[0].tolist(), shrink=0.8, ticks=ANGLE_BANDS_DEG, spacing="uniform",
                 label="angle at best moment (°)")
    legend = "× fell"
    if result.recorded_elevations_deg is not None:
        lo, hi = result.recorded_elevations_deg
        legend += f"; · above or below the reference targets' elevations ({lo:.0f}° to {hi:.0f}° from the eye)"
    fig.suptitle(f"{result.policy}: where it can point ({result.rule} rule); within {WITHIN_DEG:g}° for "
                 f"|azimuth| ≤ {WITHIN_AZIMUTH_DEG:g}°: {result.within:.0%} of targets\n{legend}", fontsize=10)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def _strict(value):
    """``value`` with every float that is not finite (NaN, infinity) replaced by None (JSON's null)."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return _strict(value.tolist())
    return value


def write_sweep(result: Sweep, out_dir: Path, grid: dict) -> dict[str, Path]:
    """``sweep.json`` and ``sweep.png`` in ``out_dir``, moved in together: an interrupted sweep leaves the
    earlier pair, never one of each. The JSON is strict: a value that is not finite is written as null."""
    paths = {"json": out_dir / "sweep.json", "figure": out_dir / "sweep.png"}
    with atomic_paths(list(paths.values())) as (json_tmp, figure_tmp):
        json_tmp.write_text(json.dumps(_strict(result.to_dict(grid)), indent=1, allow_nan=False) + "\n")
        plot_sweep(result, figure_tmp)
    return paths
