"""The README's table of bundled policies, generated: one row per bundled policy from its training summary
(``src/deixis/policies/<name>.json``) and training record, plus a baseline row that stands still (action 0,
the rest pose) measured now by the same check the trainer ran, on the same clips and held-out split.

    .venv/bin/python tools/training_table.py [--out benchmarks/results/training_table.json]

Prints the Markdown table (the README's "Trained policies (bundled)" table is this output, verbatim) and writes
the numbers as JSON. About 20 s: only the baseline row is simulated.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

from deixis.dataset import MovementRef
from deixis.default_data import default_dataset
from deixis.evaluation.training_check import evaluate_policy
from deixis.experiments import Experiment
from deixis.fileio import write_text_atomic
from deixis.rl.policy import bundled_policies, bundled_summary_file, load_policy
from deixis.sim.config import SimConfig

ORDER = ("anywhere", "anywhere-sphere", "context", "dm32", "amp-fr", "dm16-wr", "dm16", "dm4")
HEADER = ("| config | settings | samples | training time | r_I (clips) | r_G (clips) | falls (clips) | held-out split "
          "| held-out r_max | held-out r_mean | held-out falls |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
BASELINE_OF = "dm32"  # the baseline runs on this policy's clips and sim settings


class StandStill:
    """Action 0 everywhere: PD targets at the rest pose (the policies' first action before learning)."""

    name = "standing still"

    def __init__(self, like):
        self.sim_config = like.sim_config
        self.meta = {"experiment": self.name, "sim_config": like.sim_config, "obs_layout": like.meta["obs_layout"]}
        self.obs_layout = like.obs_layout

    def act(self, obs, deterministic=True):
        return np.zeros((len(obs), 28))


def settings(config: dict) -> str:
    sim, ppo = SimConfig.from_stored(config["sim"]), config["ppo"]
    reward = "style" if sim.mode == "amp" else "imitation"
    if sim.reward.w_task > 0:
        reward += " + pointing" + ("" if sim.reward.pointing_rule == "forearm" else " (eye-fingertip)")
    if sim.reward.w_precision > 0:
        reward += " + precision"
    if sim.reward.w_legibility > 0:
        reward += " + legibility"
    if sim.mode == "amp" and sim.tracking_weight > 0:
        reward += " + tracking"
    return f"{reward}; std {ppo['init_std']:g}, Adam {ppo['learning_rate']:g}".replace("0.0001", "1e-4").replace(
        "0.0003", "3e-4")


def row(name: str, s: dict, config_cell: str, settings_cell: str, samples: str, minutes: str) -> str:
    def pm(v):
        return f"{v[0]:.3f} ± {v[1]:.3f}"

    return (f"| {config_cell} | {settings_cell} | {samples} | {minutes} | {s['eval_imitation_reward']:.3f} | "
            f"{s['eval_pointing_reward']:.3f} | {s['eval_fall_rate']:.3f} | `{s.get('heldout_split', '?')}` | "
            f"{pm(s['heldout_r_max'])} | "
            f"{pm(s['heldout_r_mean'])} | {s['heldout_fall_rate']:.3f} |")


def baseline() -> dict:
    """The trainer's check (``evaluate_policy``) of a standing policy on the clips DM-32 trained on and the
    split its summary was checked on."""
    like = load_policy(BASELINE_OF)
    record = like.meta["training"]
    ds = default_dataset(progress=False)
    refs = [MovementRef.from_name(m) for m in record["dataset"]["movements"]]
    clips = [ds.movement_clip(ref, phase="full") for ref in refs]
    exp = Experiment.from_dict(record["config"], note_old_keys=False)
    heldout = ds.selection_clips(record["eval_split"])
    return {**evaluate_policy(StandStill(like), clips, exp, exp.train.eval_episodes, heldout),
            "heldout_split": record["eval_split"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/training_table.json", help="JSON output")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)

    bundled = bundled_policies()
    names = [n for n in ORDER if n in bundled] + [n for n in bundled if n not in ORDER]  # none left out
    base = baseline()
    lines = [HEADER, row("baseline", base, "standing still (action 0)", "-", "0", "-")]
    payload = {"baseline": base, "policies": {}}
    for name in names:
        summary = json.loads(bundled_summary_file(name).read_text())
        config = load_policy(name).meta["training"]["config"]
        lines.append(row(name, summary, f"`{name}`", settings(config), f"{summary['samples'] / 1e6:.2f} M",
                         f"{summary['wall_seconds'] / 60:.1f} min"))
        payload["policies"][name] = {k: v for k, v in summary.items() if k not in ("eval_history", "training")}
    table = "\n".join(lines)
    print(table)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, json.dumps({"table": table, **payload}, indent=2) + "\n")
    print(f"\nwrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
