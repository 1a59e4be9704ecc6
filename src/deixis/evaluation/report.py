"""Tables III-IV (ours beside the paper's) as Markdown, CSV and JSON, and the Fig. 5 reward-curve plots."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from deixis.evaluation.metrics import PRECISION_KEYS, SMOOTHNESS_KEYS
from deixis.evaluation.paper import PAPER_TABLE_III, PAPER_TABLE_IV
from deixis.fileio import atomic_path, write_text_atomic
from deixis.pointing import rule_label

GROUND_TRUTH = "ground truth"
COLUMN_TITLES = {"r_max": "r_max", "r_min": "r_min", "r_mean": "r_mean", "vel_r": "vel_r (r/s)",
                 "acc_r": "acc_r (r/s²)", "jerk_r": "jerk_r (r/s³)"}


def _fmt(mean: float, sd: float, keys: tuple[str, ...]) -> str:
    digits = 2 if keys is PRECISION_KEYS else (2 if abs(mean) < 100 else 1)
    return f"{mean:.{digits}f} ± {sd:.{digits}f}"


def markdown_table(results: dict[str, dict], keys: tuple[str, ...], paper: dict, title: str, note: str,
                   targets: dict[str, str] | None = None, rules: dict[str, str] | None = None) -> str:
    """One row per policy (ours), the ground truth, then the paper's rows, each cell ``mean ± sd``; the
    "targets" column says what each policy's training record knows of the evaluation targets, the "rule"
    column which pointing rule the row's reward measures (a policy's own; the paper's is the forearm rule)."""
    targets, rules = targets or {}, rules or {}
    lines = [f"**{title}**", "",
             "| model | source | rule | targets | " + " | ".join(COLUMN_TITLES[k] for k in keys) + " |",
             "|---|---|---|---|" + "---|" * len(keys)]
    for name, entry in results.items():
        source = "ours (recorded motion)" if name.startswith(GROUND_TRUTH) else "ours"
        cells = [_fmt(entry[k]["mean"], entry[k]["sd"], keys) if k in entry else "–" for k in keys]
        rule = rule_label(rules.get(name, "forearm"))
        lines.append(f"| {name} | {source} | {rule} | {targets.get(name, '–')} | " + " | ".join(cells) + " |")
    for name, row in paper.items():
        cells = [_fmt(*row[k], keys) for k in keys]
        lines.append(f"| {name} | paper | forearm | held out | " + " | ".join(cells) + " |")
    lines += ["", note]
    return "\n".join(lines) + "\n"


def write_tables(results: dict[str, dict], out_dir: Path, synthetic: bool, horizon: str,
                 heldout: dict[str, dict] | None = None, selection: str = "test",
                 rules: dict[str, str] | None = None) -> dict[str, Path]:
    """Write tables.md, tables.csv and results.json; return their paths. ``heldout`` maps a policy's row name
    to its held-out status (``HeldoutStatus.to_dict()``): what its training saw of the evaluation targets;
    ``rules`` each row to the pointing rule its reward measures (forearm where not given)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    heldout = heldout or {}
    rules = {name: (rules or {}).get(name, "forearm") for name in results}
    provenance = ("Our rows come from the SYNTHETIC dataset (not the paper's recordings); "
                  if synthetic else "Our rows come from imported recordings; ")
    note = (f"{provenance}mean ± sd over the {selection!r} episodes, horizon = {horizon}; the recorded movements are "
            "held out from every policy's training, and \"targets\" says whether each policy's training ever sampled "
            "the evaluation targets. The paper's rows are copied from its Tables III and IV.")
    targets = {**{name: "recorded" for name in results if name.startswith(GROUND_TRUTH)},
               **{name: h["status"] for name, h in heldout.items()}}
    md = (markdown_table(results, PRECISION_KEYS, PAPER_TABLE_III, "Table III: pointing rewards", note, targets,
                         rules) + "\n"
          + markdown_table(results, SMOOTHNESS_KEYS, PAPER_TABLE_IV, "Table IV: motion smoothness (lower is smoother)",
                           note, targets, rules))
    paths = {"markdown": out_dir / "tables.md", "csv": out_dir / "tables.csv", "json": out_dir / "results.json"}
    write_text_atomic(paths["markdown"], md)
    buf = io.StringIO()
    writer = csv.writer(buf)
    keys = PRECISION_KEYS + SMOOTHNESS_KEYS
    writer.writerow(["model", "source", "rule", "targets"] + [f"{k}_{s}" for k in keys for s in ("mean", "sd")])
    for name, entry in results.items():
        writer.writerow([name, "ours", rules[name], targets.get(name, "")]
                        + [entry.get(k, {}).get(s, "") for k in keys for s in ("mean", "sd")])
    for name in PAPER_TABLE_III:
        row = {**PAPER_TABLE_III[name], **PAPER_TABLE_IV[name]}
        writer.writerow([name, "paper", "forearm", "held out"] + [v for k in keys for v in row[k]])
    write_text_atomic(paths["csv"], buf.getvalue())
    payload = {"synthetic_data": synthetic, "selection": selection, "horizon": horizon, "results": results,
               "rules": rules, "heldout": heldout,
               "paper": {name: {k: {"mean": v[0], "sd": v[1]} for k, v in {**PAPER_TABLE_III[name], **PAPER_TABLE_IV[name]}.items()}
                         for name in PAPER_TABLE_III}}
    write_text_atomic(paths["json"], json.dumps(payload, indent=2) + "\n")
    return paths


QUADRANT_COLUMNS = (("angle_deg", "median", "angle° median (own rule)"), ("angle_deg", "p90", "angle° p90"),
                    ("angle_forearm_deg", "median", "forearm° median"),
                    ("angle_eye_fingertip_deg", "median", "eye-fingertip° median"), ("r_max", "mean", "r_max"),
                    ("r_mean", "mean", "r_mean"), ("jerk_r", "mean", "jerk_r (r/s³)"),
                    ("style_distance_m", "mean", "style distance (m)"),
                    ("style_distance_aligned_m", "mean", "from the onsets (m)"), ("fall_rate", "mean", "fall rate"))


def quadrant_markdown(results: dict[str, dict], selection: str) -> str:
    """Per policy, one row per quadrant of Table I (and "all"): the angle at the best moment (median, p90, under
    the policy's own rule, and under each rule), r_max, r_mean, jerk_r, style distance and fall rate."""
    lines = [f"**Per quadrant ({selection!r}): angle at the best moment, precision, smoothness, style, falls**", ""]
    for name, entry in results.items():
        if "per_quadrant" not in entry:
            continue
        lines += [f"*{name}*", "", "| quadrant | n | " + " | ".join(t for _, _, t in QUADRANT_COLUMNS) + " |",
                  "|---|---|" + "---|" * len(QUADRANT_COLUMNS)]
        rows = list(entry["per_quadrant"].items()) + [("all", entry["overall"])]
        for quad, stats in rows:
            n = stats.get("r_max", {}).get("n", 0)
            cells = [(f"{stats[k][s]:.3f}" if k == "jerk_r" or k.startswith("r_") or k.startswith("style_distance")
                      else f"{stats[k][s]:.2f}" if k == "fall_rate" else f"{stats[k][s]:.1f}") if k in stats else "–"
                     for k, s, _ in QUADRANT_COLUMNS]
            lines.append(f"| {quad} | {n} | " + " | ".join(cells) + " |")
        lines.append("")
    lines.append("Angles in degrees at each episode's best moment (the step of the smallest angle under the "
                 "policy's own pointing rule; each ground-truth row's under the rule it names, the forearm rule unless "
                 "named); style distance: the mean "
                 "key-body distance to the recorded movement; from the onsets: the same with each movement timed "
                 "from when its pointing wrist had moved 3 cm (the recorded clips start 0.25 s before their movement begins).")
    return "\n".join(lines) + "\n"


def write_quadrant_table(results: dict[str, dict], markdown: Path, selection: str) -> Path:
    """Append the per-quadrant tables to ``tables.md``."""
    write_text_atomic(markdown, markdown.read_text() + "\n" + quadrant_markdown(results, selection))
    return markdown


def plot_reward_curves(curves: dict[str, list[np.ndarray]], labels: list[str], dt: float, path: Path,
                       variant: str = "paper", max_panels: int = 4) -> Path:
    """Fig. 5: the pointing reward over time per held-out clip, one line per model and the ground truth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(max_panels, len(labels))
    fig, axes = plt.subplots(n, 1, figsize=(7, 2.4 * n), squeeze=False, sharex=False)
    for i in range(n):
        ax = axes[i, 0]
        for name, per_clip in curves.items():
            r = per_clip[i]
            style = ({"color": "black" if name == GROUND_TRUTH else "dimgray", "linewidth": 2.2, "linestyle": "--"}
                     if name.startswith(GROUND_TRUTH) else {"linewidth": 1.4})
            ax.plot(np.arange(len(r)) * dt, r, label=name, **style)
        ax.set_title(f"Clip {i + 1}: {labels[i]}", fontsize=9)
        ax.set_ylabel(f"pointing reward r_pt ({variant})")
        ax.set_ylim(0.0, 0.65 if variant == "paper" else 1.02)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time since episode start (s)")
    axes[0, 0].legend(fontsize=8, ncol=3, loc="lower right")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
