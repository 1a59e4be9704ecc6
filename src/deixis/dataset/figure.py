"""An overview figure of a dataset's single-target movements: where the targets are (top and side views,
by pointing hand), the elevations they cover from the eye, and the hand-speed profiles over the rise, per hand.
The sphere distribution's generated movements (task ``sphere``) are drawn and counted apart, labelled as generated."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from deixis.body import SHOULDER_HEIGHT, wrist_positions
from deixis.dataset.folder import Dataset
from deixis.fileio import atomic_path
from deixis.pointing import ELEVATION_BANDS, elevation_deg

HAND_COLOURS = {"right": "tab:blue", "left": "tab:orange"}


#: Formats ``plot_overview`` writes, by extension (matplotlib picks the format from it).


def plot_overview(ds: Dataset, out: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    refs = ds.movements("single") if "single" in ds.selections else ds.movements()
    generated = [r for r in ds.movements() if ds.task(r.take) == "sphere"]
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    takes = {}
    profiles: dict[str, list[np.ndarray]] = {"right": [], "left": []}
    grid = np.linspace(0.0, 1.0, 101)
    elevations: dict[str, list[float]] = {"single": [], "generated": []}
    for ref in list(refs) + list(generated):
        m = ds.movement(ref)
        p = ds.movement_target(ref).position
        crossed = (m.hand == "right") != (p[1] < 0)
        is_generated = ref in generated
        elevations["generated" if is_generated else "single"].append(float(elevation_deg(p)[0]))
        style = dict(color=HAND_COLOURS[m.hand], marker="+" if is_generated else ("x" if crossed else "o"),
                     s=22, alpha=0.5 if is_generated else 1.0)
        axes[0].scatter(p[1], p[0], **style)
        axes[1].scatter(np.hypot(p[0], p[1]) * np.sign(p[0]), p[2], **style)
        if is_generated:  # the speed panel shows the single-target movements, as Figure 1 does
            continue
        clip = takes.setdefault(ref.take, ds.load_take(ref.take))
        speed = np.linalg.norm(np.gradient(wrist_positions(clip.joints, m.hand), 1.0 / clip.fps, axis=0), axis=-1)
        t = clip.times
        rise = (t >= m.start) & (t <= m.rise_end)
        profiles[m.hand].append(np.interp(grid, (t[rise] - m.start) / max(m.rise_time, 1e-9), speed[rise]))
    axes[0].scatter([0], [0], marker="^", color="k", s=50)
    axes[0].set(xlabel="y (m, left +)", ylabel="x (m, forward +)", title="targets, top view (x: crossover)")
    axes[0].invert_xaxis()
    axes[0].set_aspect("equal")
    axes[1].axhline(SHOULDER_HEIGHT, color="grey", lw=0.8, ls="--")
    axes[1].set(xlabel="horizontal distance (m, back < 0 < front)", ylabel="height (m)",
                title="targets, side view (dashed: shoulder)")
    bins = np.arange(-90, 91, 7.5)
    axes[2].hist([elevations["single"], elevations["generated"]], bins=bins, orientation="horizontal", stacked=True,
                 color=["tab:green", "tab:grey"], label=[f"single (n={len(elevations['single'])})",
                                                        f"generated, sphere (n={len(elevations['generated'])})"])
    for lo, _ in list(ELEVATION_BANDS.values())[1:]:
        axes[2].axhline(lo, color="grey", lw=0.6, ls=":")
    axes[2].set(xlabel="movements", ylabel="elevation from the eye (deg, + up)", ylim=(-90, 90),
                title="elevations covered (dotted: bands)")
    axes[2].legend(fontsize=7)
    for hand, rows in profiles.items():
        if rows:
            a = np.array(rows)
            axes[3].plot(grid, a.mean(0), color=HAND_COLOURS[hand], label=f"{hand} (n={len(rows)})")
            axes[3].fill_between(grid, a.mean(0) - a.std(0), a.mean(0) + a.std(0), color=HAND_COLOURS[hand], alpha=0.2)
    axes[3].set(xlabel="normalised rise time", ylabel="wrist speed (m/s)", title="hand speed over the rise (mean +- sd)")
    axes[3].legend()
    kind = "SYNTHETIC dataset" if ds.synthetic else "dataset"
    extra = f" and {len(generated)} GENERATED ones at other elevations (+)" if generated else ""
    fig.suptitle(f"{kind} {ds.name}: {len(refs)} single-target movements{extra}", fontsize=10)
    fig.tight_layout()
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=80, format=out.suffix.lstrip(".") or "png")
    plt.close(fig)
    return out
