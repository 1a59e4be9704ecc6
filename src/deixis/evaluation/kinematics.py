"""Kinematics of policies measured like the recordings (``deixis evaluate --kinematics``): Table II's rows (rise
time, peak wrist speed, mean speed over the rise, hold, retraction, duration) plus when the speed peaks within the
rise and how alike the speed profile's shape is to the recordings'.

How (docs/design.md D32): each policy runs from rest toward every held-out target for the whole recorded movement's
duration. Its rollout (30 Hz) and the recorded movement clip (the dataset's rate, 120 Hz for the shipped set) go
through the same code as ``deixis analyze``: ``analysis.report.analyze_clip``, the segmenter and its metrics, wrist
speed from forward kinematics at the file's own rate. For analysis only, each file's first pose is held
``LEAD_S`` before it and its last pose ``LEAD_S`` after it, so that a rollout, which starts moving at once, has
the rest before its start that the segmenter needs. A movement that the file ends during its hold (every policy
that never retracts) is censored: it has no hold, retraction or duration, and the count says so.

Profile shape: each movement's speed over its rise (start to apex) resampled to 101 points; ``profile_r`` is
the correlation of a rollout's with its recording's (per episode); ``profile_r_of_means`` that of the mean
profiles (the score the goals read).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from deixis.analysis.metrics import PROFILE_SAMPLES, profile_correlation
from deixis.analysis.report import analyze_clip
from deixis.analysis.segment import SegmentationConfig, clip_hand_tracks, hand_speed
from deixis.analysis.tables import PAPER_MOVEMENTS
from deixis.evaluation.protocol import (EvalEpisode, Policy, control_steps, qpos_clip, robust_stats,
                                        rollout_from_rest, with_rest)
from deixis.fileio import atomic_path, write_text_atomic
from deixis.motion.clip import MotionClip

#: Rest held before and after each file while it is segmented (analysis only), s.
LEAD_S = 0.5
#: The speed traces of the figure's second panel are sampled this often (s) from the movement's start.
TRACE_DT = 1.0 / 60.0
METRICS = ("rise_time_s", "stroke_time_s", "peak_speed_m_s", "mean_speed_m_s", "peak_fraction",
           "stroke_peak_fraction", "profile_r", "hold_s", "retraction_s", "duration_s")
LABELS = {"rise_time_s": "rise (s)", "stroke_time_s": "stroke (s)", "peak_speed_m_s": "peak speed (m/s)",
          "mean_speed_m_s": "mean speed, rise (m/s)", "peak_fraction": "peak at (of rise)",
          "stroke_peak_fraction": "peak at (of stroke)", "profile_r": "profile r", "hold_s": "hold (s)",
          "retraction_s": "retraction (s)", "duration_s": "duration (s)"}
#: The paper's Table II ("both" hands) in this module's units.
PAPER_ROW = {"rise_time_s": PAPER_MOVEMENTS["both"]["rise_time_s"],
             "peak_speed_m_s": tuple(v / 1e3 for v in PAPER_MOVEMENTS["both"]["peak_speed_mm_s"]),
             "mean_speed_m_s": tuple(v / 1e3 for v in PAPER_MOVEMENTS["both"]["mean_speed_mm_s"]),
             "duration_s": PAPER_MOVEMENTS["both"]["duration_s"]}
NO_STATS = {"mean": None, "sd": None, "median": None, "p90": None, "n": 0}


@dataclass
class Kinematics:
    """One row's movements (the recordings' or a policy's), one entry per episode; None: no movement found."""

    name: str
    rate_hz: float | None  # None: the files' rates differ
    rows: list[dict[str, float | None] | None]
    rise_profiles: list[np.ndarray | None] = field(repr=False)  # mm/s, PROFILE_SAMPLES points, start to apex
    traces: list[np.ndarray | None] = field(repr=False)  # m/s every TRACE_DT s from the start to the end

    @property
    def found(self) -> int:
        return sum(row is not None for row in self.rows)

    @property
    def retracted(self) -> int:
        return sum(row is not None and row["retracted"] for row in self.rows)

    def with_profile_scores(self, reference: "Kinematics") -> "Kinematics":
        """Each episode's ``profile_r``: its rise profile's correlation with ``reference``'s of that episode."""
        for row, mine, theirs in zip(self.rows, self.rise_profiles, reference.rise_profiles):
            if row is not None:
                row["profile_r"] = (profile_correlation(mine, theirs)
                                    if mine is not None and theirs is not None else None)
        return self

    def mean_profile(self) -> tuple[np.ndarray, np.ndarray, int]:
        """Mean and sd (mm/s) of the rise profiles, and how many there are."""
        profiles = [p for p in self.rise_profiles if p is not None]
        if not profiles:
            return np.full(PROFILE_SAMPLES, np.nan), np.full(PROFILE_SAMPLES, np.nan), 0
        stack = np.stack(profiles)
        return stack.mean(0), stack.std(0), len(profiles)

    def summary(self, reference: "Kinematics") -> tuple[dict[str, dict], dict]:
        """(``kinematics``: metric -> {mean, sd, median, p90, n} over the movements that have it,
        ``kinematics_info``: rate, counts, and the mean rise profile with its correlation to ``reference``'s)."""
        stats = {}
        for key in METRICS:
            values = [row[key] for row in self.rows if row is not None and row.get(key) is not None]
            values = [v for v in values if np.isfinite(v)]
            stats[key] = robust_stats(values) if values else dict(NO_STATS)
        mean, sd, n = self.mean_profile()
        r = profile_correlation(mean, reference.mean_profile()[0]) if n else float("nan")
        info = {"rate_hz": self.rate_hz, "episodes": len(self.rows), "movements_found": self.found,
                "retracted": self.retracted, "profile_r_of_means": None if np.isnan(r) else r,
                "rise_profile_mean_mm_s": [round(float(v), 2) for v in mean] if n else None,
                "rise_profile_sd_mm_s": [round(float(v), 2) for v in sd] if n else None}
        return stats, info


def clip_kinematics(clip: MotionClip, hand: str) -> tuple[dict | None, np.ndarray | None, np.ndarray | None]:
    """(metrics, rise profile, speed trace) of ``hand``'s first pointing movement in ``clip``, segmented and
    measured as ``deixis analyze`` does; (None, None, None) when the segmenter finds none."""
    lead = int(round(LEAD_S * clip.fps))
    padded = with_rest(clip, lead, lead)
    take = analyze_clip("kinematics", "single", padded)
    found = [m for m in take.metrics if m.hand == hand]
    if not found:
        return None, None, None
    m = found[0]
    move = m.movement
    retracted = not move.end_censored
    row = {"rise_time_s": m.rise_time_s, "peak_speed_m_s": m.peak_speed_mm_s / 1e3,
           "mean_speed_m_s": None if m.mean_speed_mm_s is None else m.mean_speed_mm_s / 1e3,
           "stroke_time_s": m.stroke_time_s, "peak_fraction": m.peak_fraction,
           "stroke_peak_fraction": m.stroke_peak_fraction, "retracted": retracted,
           "hold_s": move.hold_end - move.rise_end if retracted else None,
           "retraction_s": move.end - move.hold_end if retracted else None, "duration_s": m.duration_s}
    speed = hand_speed(clip_hand_tracks(padded, frame="world")[hand], padded.fps, SegmentationConfig().cutoff_hz)
    times = np.arange(len(speed)) / padded.fps
    trace = np.interp(np.arange(move.start, move.end + 1e-9, TRACE_DT), times, speed)
    return row, (None if move.start_censored else m.rise_profile), trace


def clips_kinematics(name: str, clips: list[MotionClip], episodes: list[EvalEpisode]) -> Kinematics:
    measured = [clip_kinematics(clip, ep.hand) for clip, ep in zip(clips, episodes)]
    rates = sorted({clip.fps for clip in clips})
    return Kinematics(name, rates[0] if len(rates) == 1 else None, [m[0] for m in measured],
                      [m[1] for m in measured], [m[2] for m in measured])


def recordings_kinematics(episodes: list[EvalEpisode], name: str) -> Kinematics:
    """The recorded movements, each its own reference (``profile_r`` = 1)."""
    recorded = clips_kinematics(name, [ep.reference for ep in episodes], episodes)
    return recorded.with_profile_scores(recorded)


def policy_kinematics(policy: Policy, name: str, episodes: list[EvalEpisode], recorded: Kinematics,
                      nthread: int = 1) -> Kinematics:
    """``policy`` from rest toward every episode's target for the recorded movement's whole duration."""
    steps = np.array([control_steps(ep.duration) for ep in episodes])
    roll = rollout_from_rest(policy, np.stack([ep.target for ep in episodes]), [ep.hand for ep in episodes],
                             np.array([ep.duration for ep in episodes]), steps, nthread)
    clips = [qpos_clip(roll.qpos[i, : steps[i] + 1], 1.0 / roll.dt) for i in range(len(episodes))]
    return clips_kinematics(name, clips, episodes).with_profile_scores(recorded)


# ----- table and figure ---------------------------------------------------------------------------------
def _cell(stats: dict, digits: int = 2, median: bool = False) -> str:
    if not stats.get("n"):
        return "–"
    if median:
        return f"{stats['median']:.{digits}f}"
    return f"{stats['mean']:.{digits}f} ± {stats['sd']:.{digits}f}"


COLUMNS = (("rise_time_s", True), ("rise_time_s", False), ("stroke_time_s", True), ("peak_speed_m_s", False),
           ("mean_speed_m_s", False), ("peak_fraction", False), ("stroke_peak_fraction", False), ("profile_r", False),
           ("hold_s", False), ("retraction_s", False), ("duration_s", False))
#: Where the column of the mean profiles' correlation (one number per row) goes: after the per-movement one.
MEANS_COLUMN = COLUMNS.index(("profile_r", False)) + 1


def kinematics_markdown(rows: dict[str, tuple[dict, dict]], selection: str, synthetic: bool) -> str:
    """Table II's rows for the recordings and each policy (``rows``: name -> (kinematics, kinematics_info)),
    beside the paper's Table II."""
    titles = [LABELS[key] + (", median" if median else "") for key, median in COLUMNS]
    titles.insert(MEANS_COLUMN, "profile r, means")
    lines = [f"**Kinematics ({selection!r}), measured like the recordings: Table II's rows, mean ± sd**", "",
             "| row | rate (Hz) | movements | retracts | " + " | ".join(titles) + " |",
             "|---|---|---|---|" + "---|" * (len(COLUMNS) + 1)]
    for name, (stats, info) in rows.items():
        n, k = info["movements_found"], info["retracted"]  # of the movements the segmenter found
        retracts = ("–" if n == 0 else "all" if k == n else "no retraction in any" if k == 0
                    else f"no retraction in {n - k} of {n}")
        cells = [_cell(stats[key], 2, median) for key, median in COLUMNS]
        r = info["profile_r_of_means"]
        cells.insert(MEANS_COLUMN, "–" if r is None else f"{r:.2f}")
        rate = "mixed" if info["rate_hz"] is None else f"{info['rate_hz']:g}"
        lines.append(f"| {name} | {rate} | {n} of {info['episodes']} | {retracts} | "
                     + " | ".join(cells) + " |")
    # the paper gives means and sds, no medians
    paper = [f"{PAPER_ROW[key][0]:.2f} ± {PAPER_ROW[key][1]:.2f}" if key in PAPER_ROW and not median else "–"
             for key, median in COLUMNS]
    paper.insert(MEANS_COLUMN, "–")
    lines.append("| paper, Table II (real mocap, 83 movements) | – | 83 | yes | " + " | ".join(paper) + " |")
    source = "SYNTHETIC recordings, not the paper's" if synthetic else "imported recordings"
    lines += ["", f"Our rows ({source}): the project's segmenter and `deixis analyze`'s metrics on each file at its "
              "own rate (the rate column), wrist speed from forward kinematics, 10 Hz low-pass. Rise: start to apex (the segmenter's rise_end, corrective sub-movements included); stroke: "
              "start to where the speed first falls under 5 % of its peak. Peak at: when the speed peaks, as a "
              "fraction of the rise or stroke (minimum jerk: 0.5). Profile r: the correlation of the speed over "
              "the time-normalised rise with the recording's, per movement; \"means\": of the mean profiles. "
              "Hold, retraction and duration only for movements that retract; every policy is shown its target "
              "for the recorded movement's whole duration."]
    return "\n".join(lines) + "\n"


def plot_kinematics(rows: list[Kinematics], path: Path, selection: str) -> Path:
    """Fig. 1's speed profile for the recordings and each policy: mean ± sd over the time-normalised rise, and
    over seconds from the movement's start (hold and retraction)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (rise_ax, time_ax) = plt.subplots(1, 2, figsize=(12, 4.4), constrained_layout=True)
    pct = np.linspace(0, 100, PROFILE_SAMPLES)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, kin in enumerate(rows):
        style = {"color": "black", "ls": "--", "lw": 2} if i == 0 else {"color": colours[(i - 1) % len(colours)]}
        mean, sd, n = kin.mean_profile()
        if n:
            rate = "mixed rates" if kin.rate_hz is None else f"{kin.rate_hz:g} Hz"
            rise_ax.plot(pct, mean / 1e3, label=f"{kin.name} (n={n}, {rate})", **style)
            rise_ax.fill_between(pct, (mean - sd) / 1e3, (mean + sd) / 1e3, color=style["color"], alpha=0.1)
        traces = [t for t in kin.traces if t is not None]
        if traces:
            # drawn while at least half the movements still go on
            grid = np.full((len(traces), int(np.median([len(t) for t in traces]))), np.nan)
            for j, t in enumerate(traces):
                grid[j, : len(t)] = t[: grid.shape[1]]
            with np.errstate(invalid="ignore"):
                mean_t, sd_t = np.nanmean(grid, 0), np.nanstd(grid, 0)
            seconds = np.arange(grid.shape[1]) * TRACE_DT
            time_ax.plot(seconds, mean_t, label=kin.name, **style)
            time_ax.fill_between(seconds, mean_t - sd_t, mean_t + sd_t, color=style["color"], alpha=0.1)
    rise_ax.set_xlabel("time (% of the rise, start to apex)")
    rise_ax.set_ylabel("wrist speed (m/s)")
    rise_ax.set_title(f"Speed over the time-normalised rise, mean ± sd\n({selection!r}: the profile r's basis)",
                      fontsize=10)
    time_ax.set_xlabel("time since the movement's start (s)")
    time_ax.set_title("Speed over the whole movement: rise, hold, retraction\n"
                      "(mean ± sd of the movements still going, to the median end)", fontsize=10)
    for ax in (rise_ax, time_ax):
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def write_kinematics(rows: list[Kinematics], summaries: dict[str, tuple[dict, dict]], out_dir: Path,
                     selection: str, synthetic: bool) -> dict[str, Path]:
    """kinematics.md (the table) and kinematics.png (the profiles); ``rows[0]`` is the recordings, ``summaries``
    each row's ``Kinematics.summary``."""
    paths = {"kinematics_md": out_dir / "kinematics.md", "kinematics_png": out_dir / "kinematics.png"}
    write_text_atomic(paths["kinematics_md"], kinematics_markdown(summaries, selection, synthetic))
    plot_kinematics(rows, paths["kinematics_png"], selection)
    return paths
