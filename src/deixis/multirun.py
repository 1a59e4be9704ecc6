"""Many training runs of one experiment, and the summary over them: seeds (``deixis train --seeds``) and a grid
of settings (``deixis tune``), run as Ray tasks (a local cluster, or one started with ``ray start``) or, without
Ray, one after another.

Each run is a ``RunSpec`` (experiment, settings, folder) and writes its usual run folder (``deixis.training``),
so a run continues from its checkpoint exactly as ``deixis train --resume`` continues it. That is also the fault
handling: a worker that dies mid-run has its task retried by Ray (``MAX_RETRIES``), and the retry resumes the
folder's checkpoint, which the trainer makes bit-identical to an uninterrupted run. A run's numbers must not
depend on where it runs, so each takes a fixed number of CPUs (``cpus``): a config's "all CPUs" thread counts
(``train.update_threads`` and ``sim.physics.nthread`` of 0) become that number, whatever the worker's machine has.

The summary over runs (``runs.json``) gives each end-of-training metric's mean, sd, median, p90, n and the
Student-t 95% interval of its mean over the runs (``evaluation.protocol.seed_stats``).
"""

from __future__ import annotations

import itertools
import json
import os
import socket
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import yaml

from deixis.errors import DeixisError
from deixis.experiments import Experiment, load_experiment
from deixis.fileio import write_text_atomic
from deixis.limits import MAX_SEED
from deixis.parallel import ray_map, ray_module, task_error

RUNS_SUMMARY_FILE = "runs.json"
TUNE_SUMMARY_FILE = "tune.json"
CURVES_FILE = "curves.png"
#: Where the worker that trains a run says who it is (host, pid): to find a run's process on a cluster.
WORKER_FILE = "worker.json"
#: Ray retries a task this often when its worker dies (the retry resumes the run's checkpoint).
MAX_RETRIES = 3
#: End-of-training metrics of a run's summary.json summarised over runs ([mean, sd] pairs by their mean).
SUMMARY_METRICS = ("heldout_r_max", "heldout_r_mean", "heldout_fall_rate", "eval_imitation_reward",
                   "eval_pointing_reward", "eval_fall_rate")
MAX_SEEDS = 1000


def parse_seeds(text: str) -> list[int]:
    """``"0-4"``, ``"0,3,7"`` or ``"0-2,9"`` -> the seeds in order, each once."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        try:
            lo, dash, hi = part.partition("-")
            first, last = int(lo), int(hi) if dash else int(lo)
        except ValueError:
            raise DeixisError(f"--seeds {text}: {part!r} is not a seed or a range; write e.g. 0-4 or 0,3,7") from None
        if first < 0 or last < first:
            raise DeixisError(f"--seeds {text}: {part!r} is not an increasing range of seeds from 0 up; "
                              "write e.g. 0-4")
        if last > MAX_SEED:
            raise DeixisError(f"--seeds {text}: seeds run from 0 to {MAX_SEED}, got {last}")
        if last - first + 1 > MAX_SEEDS:  # refused before the range is spelled out
            raise DeixisError(f"--seeds {text}: more than {MAX_SEEDS} seeds")
        seeds += [s for s in range(first, last + 1) if s not in seeds]
        if len(seeds) > MAX_SEEDS:
            raise DeixisError(f"--seeds {text}: more than {MAX_SEEDS} seeds")
    return seeds


def parse_value(text: str) -> Any:
    """A setting's value as YAML reads it, with numbers such as 1e-4 read as numbers (YAML 1.1 reads a string)."""
    value = yaml.safe_load(text)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside brackets, so that a list value such as [64,64] stays one value."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    return [*parts, text[start:]]


def parse_grid(items: list[str]) -> list[dict[str, Any]]:
    """``["ppo.learning_rate=1e-4,3e-4", "train.num_envs=16,32"]`` -> every combination, as {key: value}, the
    first key varying slowest. Keys are ``section.key`` of an experiment; the seed is not a grid key."""
    axes: dict[str, list[tuple[str, Any]]] = {}
    for item in items:
        key, eq, values = item.partition("=")
        key = key.strip()
        if not eq or "." not in key or not values.strip():
            raise DeixisError(f"--grid {item}: write SECTION.KEY=V1,V2 (e.g. ppo.learning_rate=1e-4,3e-4)")
        if key == "train.seed":
            raise DeixisError("--grid train.seed: give seeds with --seeds, not as a grid key")
        if key in axes:
            raise DeixisError(f"--grid {key} is given twice; list all its values in one --grid")
        axes[key] = [(v.strip(), parse_value(v.strip())) for v in _split_top_level(values)]
    return [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())]


def point_name(settings: dict[str, tuple[str, Any]]) -> str:
    """A grid point's folder name: its settings as written, ``ppo.learning_rate=1e-4,train.num_envs=16``."""
    return ",".join(f"{k}={text}" for k, (text, _) in settings.items()).replace("/", "_").replace(" ", "")


def with_settings(exp: Experiment, settings: dict[str, Any], where: str) -> Experiment:
    """The experiment with ``section.key`` settings replaced, checked as a config file is checked."""
    d = exp.to_dict()
    for key, value in settings.items():
        *path, name = key.split(".")
        node = d
        for part in path:
            node = node.get(part) if isinstance(node, dict) else None
        if not path or not isinstance(node, dict) or name not in node or isinstance(node[name], dict):
            known = ", ".join(k for k, v in d.items() if isinstance(v, dict))
            raise DeixisError(f"{where}: {key} is not a setting of the experiment (sections: {known}; keys as in "
                              "its YAML file, e.g. sim.reward.w_task)")
        node[name] = value
    return Experiment.from_dict(d, where)


def with_fixed_threads(exp: Experiment, cpus: int) -> Experiment:
    """The experiment with "all CPUs" thread counts (0) set to ``cpus``, so its numbers do not depend on the
    machine it runs on (the update's thread count changes the last bits of the weights: docs/design.md, 7.4)."""
    settings = {}
    if exp.train.update_threads == 0:
        settings["train.update_threads"] = cpus
    if exp.sim.physics.nthread == 0:
        settings["sim.physics.nthread"] = cpus
    return with_settings(exp, settings, f"experiment {exp.name}") if settings else exp


@dataclass(frozen=True)
class RunSpec:
    """One run: an experiment (bundled name or YAML path), its settings (``section.key`` -> value, the seed
    included), its folder, the CPUs it takes, an optional time budget and the command that asked for it."""

    config: str
    out: str
    settings: tuple[tuple[str, Any], ...] = ()
    cpus: int = 1
    minutes: float | None = None
    command: str = ""
    label: dict[str, Any] = field(default_factory=dict, compare=False)

    def experiment(self) -> Experiment:
        exp = with_settings(load_experiment(self.config), dict(self.settings), f"experiment {self.config}")
        return with_fixed_threads(exp, self.cpus)


def train_one(exp: Experiment, out: str | Path, resume: bool = False, minutes: float | None = None,
              progress: bool = True, command: str | None = None) -> dict[str, Any]:
    """Train (``resume``: continue) one run into ``out``, with the periodic check from ``deixis.evaluation``
    (the one-run path of ``deixis train``). Returns the trainer's summary."""
    from deixis.evaluation.training_check import TrainingCheck
    from deixis.training.trainer import Trainer, reference_clips, training_record

    clips = reference_clips(exp.data)
    # Training and evaluation are independent packages: the check is handed to the trainer.
    check = TrainingCheck(exp, clips, exp.train.eval_split)
    if check.split is None and exp.data.source == "dataset":
        print(f"deixis: note: the dataset has no {exp.train.eval_split!r} selection, so the periodic check covers "
              "imitation only (`deixis data selections DATASET` builds train/val/test)")
    trainer = Trainer(exp, out, clips=clips, progress=progress, evaluate=check,
                      record=training_record(exp, clips, command=command, eval_split=check.split))
    return trainer.train(resume=resume, max_minutes=minutes)


def run_state(exp: Experiment, out: Path) -> str:
    """``"done"`` (a summary of the whole budget), ``"partial"`` (a checkpoint to continue) or ``"new"``."""
    from deixis.training.trainer import CHECKPOINT_FILE, SUMMARY_FILE

    summary = out / SUMMARY_FILE
    if summary.is_file():
        try:
            done = json.loads(summary.read_text())
        except (OSError, ValueError):
            done = {}
        if done.get("iterations", -1) >= exp.train.iterations and "stopped_by" not in done:
            return "done"
    return "partial" if (out / CHECKPOINT_FILE).is_file() else "new"


def run_spec(spec: RunSpec) -> dict[str, Any]:
    """The task every worker runs: train the run, continue it from its checkpoint, or read it when done."""
    from deixis.training.trainer import SUMMARY_FILE

    exp = spec.experiment()
    out = Path(spec.out)
    state = run_state(exp, out)
    if state == "done":
        return json.loads((out / SUMMARY_FILE).read_text())
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / WORKER_FILE, json.dumps({
        "host": socket.gethostname(), "pid": os.getpid(), "resumed": state == "partial",
        "started": datetime.now(timezone.utc).isoformat(timespec="seconds")}, indent=2))
    summary = train_one(exp, out, resume=state == "partial", minutes=spec.minutes, progress=False,
                        command=spec.command)
    if summary.get("interrupted"):
        raise DeixisError(f"run {out} was interrupted at iteration {summary['iteration']}; rerun with --resume")
    return summary


def run_all(specs: list[RunSpec], address: str | None = None, use_ray: bool = True,
            progress: bool = True) -> list[dict[str, Any]]:
    """Run every spec (Ray tasks when Ray is installed and ``use_ray``; otherwise one after another) and return
    their summaries in the specs' order. Uses a Ray cluster this process is already connected to, else starts a
    local one (or joins ``address``) and leaves it at the end."""
    from tqdm import tqdm

    ray = ray_module() if use_ray else None
    if use_ray and ray is None:
        if address:
            raise DeixisError(f"--ray {address}: Ray is not installed; pip install 'deixis[cluster]' (or ray)")
        print(f"deixis: note: Ray is not installed (pip install 'deixis[cluster]'), so the {len(specs)} runs "
              "run one after another")
    bar = tqdm(total=len(specs), disable=not progress, desc="runs", unit="run", dynamic_ncols=True)
    try:
        if ray is None:
            results = []
            for spec in specs:
                results.append(run_spec(spec))
                bar.update(1)
            return results
        # the runs keep their checkpoints when cancelled; --resume continues them
        return ray_map(run_spec, specs, [spec.cpus for spec in specs], address, bar, result=_task_result,
                       retries=MAX_RETRIES)
    finally:
        bar.close()


def _task_result(ray, ref, spec: RunSpec) -> dict[str, Any]:
    from ray.exceptions import WorkerCrashedError

    try:
        return task_error(ray, ref, f"run {spec.out}")
    except WorkerCrashedError:
        raise DeixisError(f"run {spec.out}: its worker died {MAX_RETRIES + 1} times; rerun with --resume to "
                          "continue from its checkpoint") from None


# ----- the summary over runs -----------------------------------------------------------------------
def metric_value(summary: dict[str, Any], key: str) -> float | None:
    value = summary.get(key)
    return value[0] if isinstance(value, list) else value


def over_runs(summaries: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Each end-of-training metric over the runs that report it: ``seed_stats`` and the values themselves."""
    from deixis.evaluation.protocol import seed_stats

    out = {}
    keys = [*SUMMARY_METRICS, "best_check_heldout_r_max"]
    for key in keys:
        if key == "best_check_heldout_r_max":
            values = [metric_value(s["best_check"], "heldout_r_max") for s in summaries if s.get("best_check")]
        else:
            values = [metric_value(s, key) for s in summaries]
        values = [v for v in values if v is not None]
        if values:
            out[key] = {**seed_stats(values), "values": values}
    return out


def summary_over_runs(specs: list[RunSpec], summaries: list[dict[str, Any]]) -> dict[str, Any]:
    runs = [{"folder": spec.out, **spec.label,
             **{k: metric_value(s, k) for k in SUMMARY_METRICS if metric_value(s, k) is not None},
             "samples": s.get("samples"), "wall_seconds": s.get("wall_seconds")}
            for spec, s in zip(specs, summaries)]
    return {"experiment": summaries[0].get("experiment") if summaries else None, "runs": runs,
            "metrics": over_runs(summaries),
            "note": "mean, sd (ddof 1), median, p90 over the runs; ci95: Student-t 95% interval of the mean"}


def format_table(title: str, metrics: dict[str, dict[str, Any]]) -> str:
    """The summary over runs as a few lines for the terminal."""
    lines = [title, f"  {'metric':<26} {'mean':>8} {'sd':>8}  {'ci95':<19} n"]
    for key, m in metrics.items():
        ci = f"[{m['ci95'][0]:.4f}, {m['ci95'][1]:.4f}]" if m.get("ci95") else "-"
        lines.append(f"  {key:<26} {m['mean']:>8.4f} {m['sd']:>8.4f}  {ci:<19} {m['n']}")
    return "\n".join(lines)


def write_curves(folder: Path, groups: list[tuple[str, list[dict[str, Any]]]]) -> Path:
    from deixis.training.curves import plot_learning_curves

    path = folder / CURVES_FILE
    plot_learning_curves(groups, path)
    return path
