"""Referential accuracy reported: ``referential.json``, Table V and its companion tables as Markdown
(``referential.md``), and the figures (``referential.png``, ``referential_eye_weight.png``,
``referential_matrix.png``), all from the payload that ``evaluation.referential`` computes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from deixis.context import DEFAULT_DISTRACTORS, SEPARATIONS_DEG
from deixis.evaluation.protocol import EvalEpisode, Policy
from deixis.evaluation.referential import CUE_ANGLES, DEFAULT_TARGETS, HOLD_RADIUS_M, REGION_SEED, referential_results
from deixis.evaluation.report import GROUND_TRUTH
from deixis.fileio import atomic_path, write_text_atomic
from deixis.observer import DEFAULT_VIEWPOINT, OBSERVERS


def evaluate_referential(policies: list[Policy], names: list[str], episodes: list[EvalEpisode], out_dir: Path,
                         n_targets: int = DEFAULT_TARGETS, view: str = DEFAULT_VIEWPOINT,
                         separations=SEPARATIONS_DEG, k: int = DEFAULT_DISTRACTORS, seed: int = REGION_SEED,
                         synthetic: bool = True, progress=None, nthread: int = 1,
                         ray_address: str | None = None) -> dict[str, Path]:
    """Write referential.json, referential.md (Table V) and referential.png; return their paths."""
    payload = referential_results(policies, names, episodes, n_targets, view, separations, k, seed, synthetic,
                                  progress, nthread, ray_address)
    return write_referential(payload, out_dir)


def write_referential(payload: dict, out_dir: Path) -> dict[str, Path]:
    """``payload`` (``referential_results``) as referential.json, referential.md and the three figures."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"referential_json": out_dir / "referential.json", "referential_md": out_dir / "referential.md",
             "referential_png": out_dir / "referential.png",
             "referential_eye_weight_png": out_dir / "referential_eye_weight.png",
             "referential_matrix_png": out_dir / "referential_matrix.png"}
    write_text_atomic(paths["referential_json"], json.dumps(payload, indent=2) + "\n")
    write_text_atomic(paths["referential_md"], table_v(payload))
    plot_referential(payload, paths["referential_png"])
    plot_eye_weight_sensitivity(payload, paths["referential_eye_weight_png"])
    plot_matrix(payload, paths["referential_matrix_png"])
    return paths


def _cell(entry: dict, key: str) -> str:
    lo, hi = entry["ci95"][key]
    return f"{entry[key]:.2f} [{lo:.2f}, {hi:.2f}]"


def table_v(payload: dict) -> str:
    """Table V as Markdown: accuracy [Wilson 95% CI] per row, observer and separation; bayes legibility too."""
    seps = [str(int(round(s))) for s in payload["separations_deg"]]
    t = payload["targets"]
    vp = payload["viewpoint"]
    lines = _worst_table(payload, seps) + [
        "", f"**Table V per observer** (viewpoint {vp['name']}; accuracy [95% CI]; bayes legibility [95% CI])", "",
        "| model | targets | observer | " + " | ".join(f"{s}°" for s in seps) + " |",
        "|---|---|---|" + "---|" * len(seps)]
    rows = _table_rows(payload)
    for name, which, res in rows:
        n = next(iter(next(iter(res.values())).values()))["n"]
        for observer in OBSERVERS:
            cells = [_cell(res[observer][s], "accuracy") for s in seps]
            lines.append(f"| {name} | {which} ({n}) | {observer} | " + " | ".join(cells) + " |")
        cells = [_cell(res["bayes"][s], "legibility") for s in seps]
        lines.append(f"| {name} | {which} ({n}) | bayes legibility | " + " | ".join(cells) + " |")
    lines += ["", "**How the gestures are made** (medians at the apex; per separation where the policy observes "
              "the distractors)", "",
              "| model | targets | separation | arm extension (m) | arm-eye angle (°) | apex at (s) | hold (s) |",
              "|---|---|---|---|---|---|---|"]
    for name, by_targets in payload.get("gesture", {}).items():
        for which, by_sep in by_targets.items():
            for sep, g in by_sep.items():
                lines.append(f"| {name} | {which} ({g['n']}) | {sep if sep == 'any' else sep + '°'} | "
                             f"{g['arm_extension_m']:.2f} | {g['arm_eye_angle_deg']:.1f} | {g['apex_time_s']:.2f} | "
                             f"{g['hold_s']:.2f} |")
    provenance = "SYNTHETIC dataset (not the paper's recordings)" if payload["synthetic_data"] else "imported recordings"
    lines += ["", f"Targets from the {provenance}: \"recorded\" = the {t['recorded']} held-out movements' targets "
              f"(the only ones with a ground truth), \"all\" = those plus {t['region']} targets drawn from the front "
              f"region (seed {t['region_seed']}), reached from rest with the hand on the target's side. "
              f"Each target among {payload['distractors']} distractors at the given separation from the pointer's "
              f"eye; the pose read is {payload['pose_read']}. Observer viewpoint: {vp['name']} ({vp['note']}). "
              "Accuracy: the observer picks the target (95% CI: Wilson); legibility: the bayes observer's "
              "posterior of the target (95% CI: bootstrap). For the deterministic arm and eye readers legibility "
              "equals accuracy. Gestures: arm extension = shoulder -> fingertip; arm-eye angle = between the arm "
              "line and the eye line through the fingertip (0: the arm lies on the eye line); hold = time the "
              f"fingertip stays within {HOLD_RADIUS_M * 100:.0f} cm of its apex position."]
    return "\n".join(lines + _cue_table(payload) + _eye_weight_table(payload, seps)) + "\n"


def _table_rows(payload: dict) -> list[tuple[str, str, dict]]:
    """(row name, which targets, results) of the Markdown tables: the recordings on their movements, then each
    policy on the recorded movements and on all targets (when there are region targets)."""
    rows = [(GROUND_TRUTH, "recorded", payload["results_recorded"][GROUND_TRUTH])]
    for name in payload["results"]:
        if name == GROUND_TRUTH:
            continue
        if payload["results_recorded"].get(name):
            rows.append((name, "recorded", payload["results_recorded"][name]))
        if payload["targets"]["region"]:
            rows.append((name, "all", payload["results"][name]))
    return rows


def _worst_table(payload: dict, seps: list[str]) -> list[str]:
    """The headline as Markdown lines: per row and separation the lowest accuracy over the observer matrix,
    with the observer and viewpoint that gave it."""
    m = payload["observer_matrix"]
    lines = [f"**Table V: referential accuracy, worst case** over {len(m['observers'])} observers x "
             f"{len(m['viewpoints'])} viewpoints (accuracy [95% CI], then the observer and viewpoint that gave it)",
             "", "| model | targets | " + " | ".join(f"{s}°" for s in seps) + " |", "|---|---|" + "---|" * len(seps)]
    rows = _table_rows(payload)
    def who(w: dict) -> str:
        if len(w["tied"]) == len(m["observers"]) * len(m["viewpoints"]):
            return "every observer"
        views = {v for o, v in w["tied"] if o == w["observer"]}
        return f"{w['observer']}, {'any viewpoint' if len(views) == len(m['viewpoints']) else w['viewpoint']}"

    for name, which, res in rows:
        worst = res["worst"]
        cells = [f"{worst[s]['accuracy']:.2f} [{worst[s]['ci95'][0]:.2f}, {worst[s]['ci95'][1]:.2f}] "
                 f"{who(worst[s])}" for s in seps]
        lines.append(f"| {name} | {which} ({worst[seps[0]]['n']}) | " + " | ".join(cells) + " |")
    lines += ["", f"Observers: {', '.join(m['observers'])}; viewpoints: {', '.join(m['viewpoints'])}. "
              "The arm and eye readings do not depend on the viewpoint in this model (\"any viewpoint\"); ties "
              "go to the lower legibility, then to the first observer and viewpoint in that order; \"every "
              "observer\": all read alike (the full matrix: `observer_matrix` in referential.json, "
              "referential_matrix.png)."]
    return lines


def _cue_table(payload: dict) -> list[str]:
    """Cue agreement at the apex as Markdown lines: median [p90] of each angle, the ground truth and each policy
    on all its targets."""
    lines = ["", "**Cue agreement at the apex** (degrees, median [p90]; per separation where the policy observes "
             "the distractors)", "",
             "| model | targets | separation | arm line to eye line | arm line to target | eye line to target |",
             "|---|---|---|---|---|---|"]
    which = "all" if payload["targets"]["region"] else "recorded"
    rows = [(GROUND_TRUTH, "recorded", payload["cue_agreement"][GROUND_TRUTH]["recorded"])]
    rows += [(name, which, by[which]) for name, by in payload["cue_agreement"].items() if name != GROUND_TRUTH]
    for name, which, by_sep in rows:
        for sep, c in by_sep.items():
            cells = [f"{c[key]['median']:.1f} [{c[key]['p90']:.1f}]" for key in CUE_ANGLES]
            lines.append(f"| {name} | {which} ({c[CUE_ANGLES[0]]['n']}) | {sep if sep == 'any' else sep + '°'} | "
                         + " | ".join(cells) + " |")
    lines += ["", "Arm line: shoulder -> fingertip, without the observers' vertical bias; eye line: the pointer's "
              "eye -> fingertip; 0 between them: the cues agree, and a target on both is read alike by every "
              "observer."]
    return lines


def _eye_weight_table(payload: dict, seps: list[str]) -> list[str]:
    """The eye-weight sensitivity as Markdown lines: bayes accuracy per row, weight and separation."""
    sens = payload.get("eye_weight_sensitivity")
    if not sens:
        return []
    weights = [f"{w:g}" for w in sens["weights"]]
    lines = ["", f"**How much the bayes reading's eye weight matters** (accuracy: {sens['note']})", "",
             "| model | targets | w | " + " | ".join(f"{s}°" for s in seps) + " |",
             "|---|---|---|" + "---|" * len(seps)]
    rows = [(GROUND_TRUTH, "recorded", sens["results_recorded"][GROUND_TRUTH])]
    which = "all" if payload["targets"]["region"] else "recorded"
    rows += [(name, which, res) for name, res in sens["results"].items() if name != GROUND_TRUTH]
    for name, which, res in rows:
        n = res[weights[0]][seps[0]]["n"]
        for w in weights:
            mark = " (default)" if float(w) == sens["default"] else ""
            cells = [f"{res[w][s]['accuracy']:.2f}" for s in seps]
            lines.append(f"| {name} | {which} ({n}) | {w}{mark} | " + " | ".join(cells) + " |")
    return lines


def _accuracy_line(ax, x, entries: list[dict], name: str) -> None:
    """One row's accuracy at each x, with its 95% Wilson interval; the ground truth dashed in black."""
    acc = np.array([e["accuracy"] for e in entries])
    ci = np.array([e["ci95"]["accuracy"] for e in entries])
    style = {"color": "black", "linestyle": "--", "linewidth": 2.0} if name == GROUND_TRUTH else {"linewidth": 1.4}
    ax.errorbar(x, acc, yerr=np.maximum([acc - ci[:, 0], ci[:, 1] - acc], 0.0), marker="o", capsize=3,
                label=f"{name} (n={entries[0]['n']})", **style)


def _save_figure(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def plot_referential(payload: dict, path: Path) -> Path:
    """Accuracy against separation, a panel for the worst case over the observer matrix and one per observer
    from the viewpoint, one line per row (policies on all targets, the ground truth on the recorded ones), with
    95% Wilson intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    seps = payload["separations_deg"]
    keys = [str(int(round(s))) for s in seps]
    observers = ["worst"] + list(OBSERVERS)
    fig, axes = plt.subplots(1, len(observers), figsize=(4.0 * len(observers), 3.4), sharey=True, squeeze=False)
    rows = {GROUND_TRUTH: payload["results_recorded"][GROUND_TRUTH],
            **{n: r for n, r in payload["results"].items() if n != GROUND_TRUTH}}
    t = payload["targets"]
    for ax, observer in zip(axes[0], observers):
        for name, res in rows.items():
            entries = [res[observer][k] if observer != "worst" else
                       {**res["worst"][k], "ci95": {"accuracy": res["worst"][k]["ci95"]}} for k in keys]
            _accuracy_line(ax, seps, entries, name)
        ax.axhline(1.0 / (payload["distractors"] + 1), color="grey", linewidth=0.8, linestyle=":")
        ax.set_xscale("log")
        ax.set_xticks(seps)
        ax.set_xticklabels([f"{s:g}°" for s in seps])
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_title("worst case over observers x viewpoints" if observer == "worst" else f"observer: {observer}"
                     + f" ({payload['viewpoint']['name']})", fontsize=10)
        ax.set_xlabel("distractor separation (from the eye)")
        ax.set_ylim(0.0, 1.02)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(f"referential accuracy (K = {payload['distractors']})")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Referential accuracy: the worst case, then each observer from {payload['viewpoint']['name']}; "
                 f"policies on {t['total']} "
                 f"targets, ground truth on {t['recorded']} recorded (dotted: chance)", fontsize=9)
    return _save_figure(fig, path)


def plot_eye_weight_sensitivity(payload: dict, path: Path) -> Path:
    """bayes accuracy against the eye line's weight, one panel per separation, one line per row (policies on all
    targets, the ground truth on the recorded ones), with 95% Wilson intervals; the viewpoint's default dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sens = payload["eye_weight_sensitivity"]
    weights = sens["weights"]
    keys = [str(int(round(s))) for s in payload["separations_deg"]]
    rows = {GROUND_TRUTH: sens["results_recorded"][GROUND_TRUTH],
            **{n: r for n, r in sens["results"].items() if n != GROUND_TRUTH}}
    fig, axes = plt.subplots(1, len(keys), figsize=(3.2 * len(keys), 3.3), sharey=True, squeeze=False)
    for ax, sep in zip(axes[0], keys):
        for name, res in rows.items():
            _accuracy_line(ax, weights, [res[f"{w:g}"][sep] for w in weights], name)
        ax.axvline(sens["default"], color="grey", linewidth=1.0, linestyle="--")
        ax.axhline(1.0 / (payload["distractors"] + 1), color="grey", linewidth=0.8, linestyle=":")
        ax.set_title(f"separation {sep}°", fontsize=10)
        ax.set_xlabel("eye weight w (0 arm line, 1 eye line)")
        ax.set_xticks(weights)
        ax.set_ylim(0.0, 1.02)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("bayes referential accuracy")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"How much the bayes reading's eye weight matters, viewpoint {payload['viewpoint']['name']} "
                 f"(dashed: its default w = {sens['default']:g}; dotted: chance)", fontsize=9)
    return _save_figure(fig, path)


def plot_matrix(payload: dict, path: Path) -> Path:
    """The observer x viewpoint matrix as heatmaps of accuracy: a row of panels per model (policies on all
    targets, the ground truth on the recorded ones), a panel per separation; the worst cell outlined."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = payload["observer_matrix"]
    observers, views = m["observers"], m["viewpoints"]
    keys = [str(int(round(s))) for s in payload["separations_deg"]]
    rows = {GROUND_TRUTH: m["results_recorded"][GROUND_TRUTH],
            **{n: r for n, r in m["results"].items() if n != GROUND_TRUTH}}
    worst = {GROUND_TRUTH: payload["results_recorded"][GROUND_TRUTH]["worst"],
             **{n: payload["results"][n]["worst"] for n in rows if n != GROUND_TRUTH}}
    fig, axes = plt.subplots(len(rows), len(keys), figsize=(2.6 * len(keys), 2.6 * len(rows)), squeeze=False)
    for r, (name, res) in enumerate(rows.items()):
        for c, sep in enumerate(keys):
            ax = axes[r, c]
            acc = np.array([[res[o][v][sep]["accuracy"] for v in views] for o in observers])
            ax.imshow(acc, vmin=0.0, vmax=1.0, cmap="viridis", aspect="auto")
            for (i, j), a in np.ndenumerate(acc):
                ax.text(j, i, f"{a:.2f}", ha="center", va="center", fontsize=6,
                        color="white" if a < 0.5 else "black")
            w = worst[name][sep]
            i, j = observers.index(w["observer"]), views.index(w["viewpoint"])
            ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red", linewidth=1.8))
            ax.set_xticks(range(len(views)))
            ax.set_xticklabels(views, fontsize=7)
            ax.set_yticks(range(len(observers)))
            ax.set_yticklabels(observers if c == 0 else [], fontsize=7)
            n = res[observers[0]][views[0]][sep]["n"]
            ax.set_title(f"{name} (n={n}), {sep}°: worst {w['accuracy']:.2f}", fontsize=8)
    fig.suptitle("Referential accuracy per observer x viewpoint (red: the worst case, the headline)", fontsize=9)
    return _save_figure(fig, path)
