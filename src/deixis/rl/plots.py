"""Learning curves from training summaries: deterministic evaluation against samples, one line per run."""

from __future__ import annotations

import json
from pathlib import Path

from deixis.fileio import atomic_path

PANELS = (("eval_imitation_reward", "imitation reward r_I (from clip start)"),
          ("heldout_r_max", "held-out r_max (pointing, from rest)"),
          ("eval_fall_rate", "fall rate (from clip start)"))


def plot_learning_curves(summary_files: list[str | Path], path: str | Path, x_axis: str = "samples") -> None:
    """One PNG with a panel per metric; x = training samples (millions) or training time (``"minutes"``, from
    the time each evaluation records)."""
    if x_axis not in ("samples", "minutes"):
        raise ValueError(f"x_axis must be 'samples' or 'minutes', got {x_axis!r}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 3.2))
    for file in summary_files:
        summary = json.loads(Path(file).read_text())
        history = summary.get("eval_history", [])
        final = {"samples": summary["samples"], "wall_seconds": summary.get("wall_seconds"),
                 **{k: summary.get(k) for k, _ in PANELS}}
        points = [*history, final] if not history or history[-1]["samples"] != summary["samples"] else history
        if x_axis == "minutes":
            points = [p for p in points if p.get("wall_seconds") is not None]
        x = [p["samples"] / 1e6 if x_axis == "samples" else p["wall_seconds"] / 60 for p in points]
        for ax, (key, _) in zip(axes, PANELS):
            y = [p[key][0] if isinstance(p.get(key), list) else p.get(key) for p in points]
            if all(v is not None for v in y):
                ax.plot(x, y, marker="o", ms=3, label=summary["experiment"])
    for ax, (_, title) in zip(axes, PANELS):
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("samples (M)" if x_axis == "samples" else "training time (min)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)
