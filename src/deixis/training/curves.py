"""Learning curves from training summaries: deterministic evaluation against samples, one line per run, or for a
group of runs (seeds of one setting) their mean with a band of one sd either side."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from deixis.errors import DeixisError, FormatError
from deixis.fileio import atomic_path

PANELS = (("eval_imitation_reward", "imitation reward r_I (from clip start)"),
          ("heldout_r_max", "held-out r_max (pointing, from rest)"),
          ("eval_fall_rate", "fall rate (from clip start)"))


def load_run_summary(run: str | Path) -> tuple[str, dict[str, Any]]:
    """(label, summary) of a run folder (``summary.json``, or ``checkpoint.pt`` while it trains), a summary JSON
    file, or a bundled policy's name. Raises DeixisError when there is nothing to plot."""
    from deixis.rl.policy import bundled_name, bundled_summary_file

    path = Path(run)
    name = None if path.exists() else bundled_name(run)
    if name is not None:
        return name, _read_summary(bundled_summary_file(name))
    if path.is_dir():
        if (path / "summary.json").is_file():
            return path.name, _read_summary(path / "summary.json")
        if (path / "checkpoint.pt").is_file():
            return path.name, _summary_from_checkpoint(path / "checkpoint.pt")
        raise DeixisError(f"{path}: no summary.json or checkpoint.pt here; give a folder written by `deixis train`")
    if path.is_file():
        return path.stem, _read_summary(path)
    raise DeixisError(f"{run}: no such run folder, summary file or bundled policy")


def _read_summary(path: Path) -> dict[str, Any]:
    try:
        summary = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise FormatError(path, f"not a readable summary JSON ({err})") from None
    if not isinstance(summary, dict) or "samples" not in summary or "experiment" not in summary:
        raise FormatError(path, "not a training summary (written by `deixis train` as summary.json)")
    return summary


def _summary_from_checkpoint(path: Path) -> dict[str, Any]:
    from deixis.rl.checkpoint import load_checkpoint

    state = load_checkpoint(path)
    counters = state["counters"]
    return {"experiment": state["experiment"]["name"], "samples": counters["samples"],
            "wall_seconds": counters["wall_seconds"], "eval_history": counters["evaluations"]}


def load_runs(run: str | Path) -> list[tuple[str, list[dict[str, Any]]]]:
    """What ``deixis curves`` draws for one argument: a run (``load_run_summary``) as a group of one; a folder of
    runs (``deixis train --seeds``) as one group; a folder of such folders (``deixis tune``) as a group each."""
    path = Path(run)
    if path.is_dir() and not _is_run(path):
        children = sorted(p for p in path.iterdir() if p.is_dir())
        runs = [p for p in children if _is_run(p)]
        if runs:
            return [(path.name, [load_run_summary(p)[1] for p in runs])]
        groups = [g for p in children for g in load_runs(p) if any(_is_run(c) for c in p.iterdir() if c.is_dir())]
        if groups:
            return groups
    label, summary = load_run_summary(run)
    return [(label, [summary])]


def _is_run(path: Path) -> bool:
    return (path / "summary.json").is_file() or (path / "checkpoint.pt").is_file()


def _points(summary: dict[str, Any], x_axis: str) -> tuple[list[float], dict[str, list[float | None]]]:
    """x and each panel's y at a run's evaluations (its final numbers appended when no check was at the end)."""
    history = summary.get("eval_history", [])
    final = {"samples": summary["samples"], "wall_seconds": summary.get("wall_seconds"),
             **{k: summary.get(k) for k, _ in PANELS}}
    points = [*history, final] if not history or history[-1]["samples"] != summary["samples"] else history
    if x_axis == "minutes":
        points = [p for p in points if p.get("wall_seconds") is not None]
    x = [p["samples"] / 1e6 if x_axis == "samples" else p["wall_seconds"] / 60 for p in points]
    ys = {key: [p[key][0] if isinstance(p.get(key), list) else p.get(key) for p in points] for key, _ in PANELS}
    return x, ys


def plot_learning_curves(runs: list[tuple[str, dict[str, Any] | list[dict[str, Any]]]], path: str | Path,
                         x_axis: str = "samples") -> None:
    """One PNG with a panel per metric and a line per (label, summary) pair from ``load_run_summary``; a label
    with a list of summaries (``load_runs``) is drawn as their mean over the evaluations they share, with a band
    of one sd. x = training samples (millions) or training time (``"minutes"``, from each evaluation's time)."""
    if x_axis not in ("samples", "minutes"):
        raise ValueError(f"x_axis must be 'samples' or 'minutes', got {x_axis!r}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 3.2))
    for label, summaries in runs:
        group = summaries if isinstance(summaries, list) else [summaries]
        curves = [_points(s, x_axis) for s in group]
        n = min(len(x) for x, _ in curves)  # the evaluations every run of the group has reached
        x = np.mean([c[0][:n] for c in curves], axis=0)
        name = label if len(group) == 1 else f"{label} (mean ± sd of {len(group)})"
        for ax, (key, _) in zip(axes, PANELS):
            y = [c[1][key][:n] for c in curves]
            if not all(v is not None for row in y for v in row):
                continue
            mean = np.mean(y, axis=0)
            line, = ax.plot(x, mean, marker="o", ms=3, label=name)
            if len(group) > 1:
                sd = np.std(y, axis=0, ddof=1)
                ax.fill_between(x, mean - sd, mean + sd, color=line.get_color(), alpha=0.25, lw=0)
    for ax, (_, title) in zip(axes, PANELS):
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("samples (M)" if x_axis == "samples" else "training time (min)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)
