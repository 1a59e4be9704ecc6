"""The paper's Tables I and II from an analysis, each of our numbers beside the paper's, as the
``tables.json`` dictionary, CSV rows and a Markdown report.

Both tables cover the single-target takes, as in the paper. Table I counts movements by their target's
quadrant. Table II gives mean ± sd (sample sd, ddof=1) over all movements ("both"), the dominant hand's
and the other hand's (duration over complete movements only, each metric with its own n: see
``deixis.analysis.metrics`` on censored movements); the dominant hand is the dataset's ``dominant_hand`` (the paper's actor: right).
Beside Table II (the paper does not report them): when the speed peaks, as a fraction of the rise and of the
main stroke, and the stroke's duration (``deixis.analysis.metrics``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from deixis.pointing import QUADRANTS, RULES
from deixis.stats import mean_sd
from deixis.paper import TABLE_I_COUNTS, TABLE_I_HANDS, TABLE_II

TABLES_FORMAT = "deixis-analysis-tables"
TABLES_VERSION = 1
GROUPS = ("both", "dominant", "non_dominant")
METRICS = ("duration_s", "rise_time_s", "peak_speed_mm_s", "mean_speed_mm_s")
METRIC_LABELS = {
    "duration_s": "Duration (s)",
    "rise_time_s": "Rise time (s)",
    "peak_speed_mm_s": "Peak velocity (mm/s)",
    "mean_speed_mm_s": "Mean velocity over the rise (mm/s)",
}
#: Measured as Table II's metrics are, but not in the paper: a line of their own beside the table.
EXTRA_METRICS = ("peak_fraction", "stroke_time_s", "stroke_peak_fraction")
EXTRA_LABELS = {"peak_fraction": "Time to peak speed (fraction of the rise; minimum jerk: 0.5)",
                "stroke_time_s": "Stroke time (s; the rise without its corrective sub-movements)",
                "stroke_peak_fraction": "Time to peak speed (fraction of the stroke)"}
PRECISION_KEYS = ("angle_deg", "theta_hat", "reward")
PRECISION_LABELS = {"angle_deg": "angle (deg)", "theta_hat": "theta_hat", "reward": "reward r_pt (paper)"}
RULE_LABELS = {"forearm": "forearm rule", "eye_fingertip": "eye-fingertip rule"}

#: The paper's section III numbers (Tables I and II; deixis.paper), as the tables print them (speeds in mm/s).
PAPER_TARGET_COUNTS = TABLE_I_COUNTS
PAPER_HANDS = TABLE_I_HANDS
PAPER_MOVEMENTS = {
    group: {"duration_s": TABLE_II[hand]["duration"], "rise_time_s": TABLE_II[hand]["rise_time"],
            "peak_speed_mm_s": tuple(int(round(v * 1000)) for v in TABLE_II[hand]["peak_speed"]),
            "mean_speed_mm_s": tuple(int(round(v * 1000)) for v in TABLE_II[hand]["mean_speed"])}
    for group, hand in (("both", "both"), ("dominant", "right"), ("non_dominant", "left"))
}
TASK = "single"


def summary(values: list[float]) -> dict[str, float | int | None]:
    """``deixis.stats.mean_sd`` of the values that are there (not None, finite)."""
    return mean_sd([v for v in values if v is not None and np.isfinite(v)])


def build_tables(analysis) -> dict[str, Any]:
    """The ``tables.json`` content: target_counts, hands, movements (the issue's keys) plus precision,
    provenance, the paper's numbers and what was skipped."""
    moves = analysis.metrics(TASK)
    dom = analysis.dominant_hand
    groups = {
        "both": moves,
        "dominant": [m for m in moves if m.hand == dom],
        "non_dominant": [m for m in moves if m.hand != dom],
    }
    counts = {q: 0 for q in QUADRANTS}
    for m in moves:
        if m.quadrant is not None:
            counts[m.quadrant] += 1
    hands = {"right": sum(m.hand == "right" for m in moves), "left": sum(m.hand == "left" for m in moves)}
    movements = {g: {k: summary([getattr(m, k) for m in ms]) for k in METRICS + EXTRA_METRICS}
                 for g, ms in groups.items()}
    precision = {
        g: {rule: {k: summary([getattr(m.apex[rule], k) for m in ms if rule in m.apex]) for k in PRECISION_KEYS}
            for rule in RULES}
        for g, ms in groups.items()
    }
    per_task: dict[str, int] = {}
    for t in analysis.takes:
        per_task[t.task] = per_task.get(t.task, 0) + len(t.movements)
    return {
        "format": TABLES_FORMAT,
        "format_version": TABLES_VERSION,
        "dataset": analysis.dataset,
        "synthetic": analysis.synthetic,
        "provenance": analysis.provenance,
        "task": TASK,
        "dominant_hand": dom,
        "target_counts": counts,
        "hands": hands,
        "movements": movements,
        "precision_at_apex": precision,
        "movements_per_task": per_task,
        "censored": {"end": sum(m.movement.end_censored for m in moves),
                     "start": sum(m.movement.start_censored for m in moves)},
        "paper": {
            "target_counts": PAPER_TARGET_COUNTS,
            "hands": PAPER_HANDS,
            "movements": {g: {k: {"mean": v[0], "sd": v[1]} for k, v in d.items()} for g, d in PAPER_MOVEMENTS.items()},
        },
        "skipped": analysis.notes,
        **({"marker_roles": dict(analysis.marker_roles)} if getattr(analysis, "marker_roles", None) else {}),
    }


# ----- rows and text ------------------------------------------------------------------------------
def _quadrant(fb: str, lr: str, tb: str) -> str:
    return f"{fb}_{lr}_{tb}"


def table1_rows(data: dict[str, Any]) -> list[dict[str, Any]]:
    counts = data["target_counts"]
    return [{"quadrant": q, "count": counts[q], "paper_count": PAPER_TARGET_COUNTS[q]} for q in QUADRANTS]


def table2_rows(data: dict[str, Any]) -> list[dict[str, Any]]:
    rows = []
    for k in METRICS:
        for g in GROUPS:
            s = data["movements"][g][k]
            p = PAPER_MOVEMENTS[g][k]
            rows.append({"metric": k, "group": g, "mean": s["mean"], "sd": s["sd"], "n": s["n"],
                         "paper_mean": float(p[0]), "paper_sd": float(p[1])})
    for k in EXTRA_METRICS:
        for g in GROUPS:
            s = data["movements"][g].get(k)
            if s is not None:  # a tables.json from before the metric has none
                rows.append({"metric": k, "group": g, "mean": s["mean"], "sd": s["sd"], "n": s["n"],
                             "paper_mean": None, "paper_sd": None})
    for rule in RULES:
        for k in PRECISION_KEYS:
            for g in GROUPS:
                s = data["precision_at_apex"][g][rule][k]
                rows.append({"metric": f"apex_{rule}_{k}", "group": g, "mean": s["mean"], "sd": s["sd"],
                             "n": s["n"], "paper_mean": None, "paper_sd": None})
    return rows


def _pm(s: dict[str, Any], digits: int) -> str:
    if s.get("mean") is None:
        return "—"
    sd = "—" if s.get("sd") is None or s.get("n", 2) < 2 else f"{s['sd']:.{digits}f}"  # no sd of one value
    return f"{s['mean']:.{digits}f} ± {sd}"


def _digits(metric: str) -> int:
    return 0 if "mm_s" in metric or metric == "angle_deg" else 2


def data_note(data: dict[str, Any]) -> str:
    """Where our numbers come from; synthetic data says so in capitals."""
    where = f"dataset \"{data['dataset']}\": {data['provenance']}"
    if data["synthetic"]:
        if "synthetic" not in data["provenance"].lower():
            where += " (SYNTHETIC)"
        return f"Ours: {where}. The paper's numbers come from its motion-capture recordings."
    return f"Ours: {where}."


def table1_markdown(data: dict[str, Any]) -> str:
    c = data["target_counts"]
    total = sum(c.values())
    lines = [
        f"**Table I. Single target position counts: ours (paper).** {data_note(data)} "
        f"{total} movements (paper: {sum(PAPER_TARGET_COUNTS.values())}).",
        "",
        "| | Front Left | Front Right | Back Left | Back Right |",
        "|---|---|---|---|---|",
    ]
    for tb in ("top", "bottom"):
        cells = [f"{c[_quadrant(fb, lr, tb)]} ({PAPER_TARGET_COUNTS[_quadrant(fb, lr, tb)]})"
                 for fb in ("front", "back") for lr in ("left", "right")]
        lines.append(f"| **{tb.capitalize()}** | " + " | ".join(cells) + " |")
    h = data["hands"]
    lines += ["", f"Hands: right {h['right']} (paper {PAPER_HANDS['right']}), left {h['left']} "
              f"(paper {PAPER_HANDS['left']}); dominant hand: {data['dominant_hand']}."]
    return "\n".join(lines)


def table2_markdown(data: dict[str, Any]) -> str:
    dom = data["dominant_hand"]
    other = "left" if dom == "right" else "right"
    lines = [
        f"**Table II. Single target pointing movements, mean ± sd: ours and the paper's.** {data_note(data)}",
        "",
        f"| | Both | Both (paper) | Dominant ({dom}) | Dominant (paper) | Non-dominant ({other}) "
        "| Non-dominant (paper) |",
        "|---|---|---|---|---|---|---|",
        "| **n** | " + " | ".join(
            f"{data['movements'][g]['peak_speed_mm_s']['n']} | {p}"
            for g, p in zip(GROUPS, (83, PAPER_HANDS["right"], PAPER_HANDS["left"]))) + " |",
    ]
    for k in METRICS:
        d = _digits(k)
        cells = []
        # A metric that censored movements lack says over how many movements it is taken.
        partial = any(data["movements"][g][k]["n"] != data["movements"][g]["peak_speed_mm_s"]["n"] for g in GROUPS)
        for g in GROUPS:
            p = PAPER_MOVEMENTS[g][k]
            s = data["movements"][g][k]
            ours = _pm(s, d) + (f" (n={s['n']})" if partial else "")
            cells += [ours, _pm({"mean": p[0], "sd": p[1]}, d)]
        label = METRIC_LABELS[k] + (", complete movements" if partial and k == "duration_s" else "")
        lines.append(f"| **{label}** | " + " | ".join(cells) + " |")
    for rule in RULES:
        for k in PRECISION_KEYS:
            d = 1 if k == "angle_deg" else 3
            cells = []
            for g in GROUPS:
                cells += [_pm(data["precision_at_apex"][g][rule][k], d), "—"]
            lines.append(f"| **Apex {PRECISION_LABELS[k]}, {RULE_LABELS[rule]}** | " + " | ".join(cells) + " |")
    censored = data.get("censored", {})
    if censored.get("end") or censored.get("start"):
        lines += ["", f"Censored movements: {censored.get('end', 0)} end with the take (no retraction recorded: "
                  f"hold_end and end are the take's last frame), {censored.get('start', 0)} begin with it. "
                  "Duration is over complete movements only; rise time and mean velocity over every movement "
                  "whose start was recorded; peak velocity and apex precision over every movement."]
    lines += ["", "Speeds: central differences of the low-pass filtered (10 Hz Butterworth, zero phase) wrist "
              "positions; the mean velocity is taken over the rise (start to apex). Apex precision rows are ours "
              "only (the paper reports them as Fig. 1's profile)."]
    return "\n".join(lines)


def extra_metrics_markdown(data: dict[str, Any]) -> str:
    """The metrics beside Table II, one line each: ours per hand group (the paper does not report them)."""
    dom = data["dominant_hand"]
    names = {"both": "both", "dominant": f"dominant ({dom})",
             "non_dominant": f"non-dominant ({'left' if dom == 'right' else 'right'})"}
    lines = []
    for k in EXTRA_METRICS:
        if k not in data["movements"]["both"]:
            continue
        cells = [f"{names[g]} {_pm(data['movements'][g][k], 2)} (n={data['movements'][g][k]['n']})" for g in GROUPS]
        lines.append(f"{EXTRA_LABELS[k]}, mean ± sd, not in the paper: " + "; ".join(cells) + ".")
    return "\n".join(lines)


def tables_i_ii_markdown(data: dict[str, Any]) -> str:
    """Tables I and II one after the other, as ``deixis analyze`` prints them (and the README shows them)."""
    return table1_markdown(data) + "\n\n" + table2_markdown(data)


def markdown_report(data: dict[str, Any], notes: list[str], figure_files: list[str]) -> str:
    parts = [f"# Dataset analysis: {data['dataset']}", "", table1_markdown(data), "", table2_markdown(data), "",
             extra_metrics_markdown(data), ""]
    per_task = ", ".join(f"{k}: {v}" for k, v in sorted(data["movements_per_task"].items()))
    parts += [f"Movements found per task: {per_task}.", ""]
    if data.get("marker_roles"):
        parts += ["## Marker roles", ""]
        for roles, takes in data["marker_roles"].items():
            parts.append(f"- {roles} ({len(takes)} take{'s' if len(takes) != 1 else ''}: "
                         f"{', '.join(takes[:5])}{', ...' if len(takes) > 5 else ''})")
        parts.append("")
    if figure_files:
        parts += ["## Figures", ""] + [f"![{f}]({f})" for f in figure_files] + [""]
    parts += ["## Skipped or noted", ""]
    parts += [f"- {n}" for n in notes] if notes else ["- nothing"]
    return "\n".join(parts) + "\n"
