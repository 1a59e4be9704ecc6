"""Evaluate a set of policies on a dataset's held-out episodes and write the tables and figures."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from deixis.dataset import Dataset
from deixis.errors import DeixisError
from deixis.evaluation.protocol import (
    CONTROL_HZ,
    DEFAULT_HORIZON,
    EvalEpisode,
    HeldoutStatus,
    Policy,
    PolicyResult,
    check_heldout,
    ground_truth_name,
    ground_truth_result,
    policy_rule,
    heldout_episodes,
    run_policy,
    space_summary,
    spans_space,
)
from deixis.evaluation.kinematics import Kinematics, policy_kinematics, recordings_kinematics, write_kinematics
from deixis.evaluation.report import plot_reward_curves, write_quadrant_table, write_tables
from deixis.fileio import write_text_atomic
from deixis.parallel import each


@dataclass
class Evaluation:
    episodes: list[EvalEpisode]
    results: list[PolicyResult]  # the ground truth first (one row per rule), then the policies
    paths: dict[str, Path]
    heldout: dict[str, HeldoutStatus]  # per policy row: what its training saw of the evaluation targets


def measure_kinematics(policies: list[Policy], names: list[str], episodes: list[EvalEpisode],
                       results: list[PolicyResult], progress=None, ray_address: str | None = None) -> list[Kinematics]:
    """The recordings' kinematics (into the ground-truth row) and each policy's (into its row's summary)."""
    recorded = recordings_kinematics(episodes, results[0].name)

    def one(pair):
        policy, name = pair
        if progress and ray_address is None:
            progress(f"kinematics of {name}: {len(episodes)} rollouts of the recorded movements' durations")
        return policy_kinematics(policy, name, episodes, recorded)

    if progress and ray_address is not None:
        progress(f"kinematics of {len(policies)} policies as Ray tasks")
    measured = [recorded, *each(one, list(zip(policies, names)), ray_address, "kinematics of", names)]
    by_name = {r.name: r for r in results}
    for kin in measured:
        stats, info = kin.summary(recorded)
        by_name[kin.name].summary.update({"kinematics": stats, "kinematics_info": info})
    return measured


def row_names(policies: list[Policy]) -> list[str]:
    """Table rows are named by experiment; policies of the same experiment also get their file's name."""
    names = [policy.name for policy in policies]
    out = []
    for policy, name in zip(policies, names):
        if names.count(name) > 1:
            source = getattr(policy, "source", "") or "?"
            name = f"{name} [{source if source == 'bundled' else Path(source).name}]"
        out.append(name)
    if len(set(out)) < len(out):
        dupes = sorted({n for n in out if out.count(n) > 1})
        raise DeixisError(f"policies {', '.join(dupes)} are given more than once; give each policy once")
    return out


def evaluate(policies: list[Policy], ds: Dataset, out_dir: Path, horizon: str = DEFAULT_HORIZON,
             selection: str = "test", allow_train_targets: bool = False, progress=None,
             kinematics: bool = False, ray_address: str | None = None) -> Evaluation:
    """Tables III-IV and Fig. 5 of ``policies`` on ``selection``; with ``kinematics`` also Table II's rows
    measured like the recordings (``deixis.evaluation.kinematics``: kinematics.md, kinematics.png, and each
    row's ``kinematics`` and ``kinematics_info`` in results.json). ``ray_address`` (``""``: a local cluster)
    rolls the policies out as Ray tasks, one per policy; the results are the same as here."""
    episodes = heldout_episodes(ds, selection)
    names = row_names(policies)
    # refuse before spending any time
    heldout = {name: check_heldout(policy, episodes, allow_train_targets) for policy, name in zip(policies, names)}
    # the recordings under the paper's forearm rule, and under each other rule a policy was trained with
    rules = ["forearm"] + sorted({policy_rule(p) for p in policies} - {"forearm"})
    results = [ground_truth_result(episodes, horizon, rule=rule) for rule in rules]

    def one(pair):
        policy, name = pair
        if progress and ray_address is None:
            progress(f"evaluating {name} on {len(episodes)} held-out targets ({heldout[name].label()})")
        return run_policy(policy, episodes, horizon)

    if progress and ray_address is not None:
        progress(f"evaluating {len(policies)} policies on {len(episodes)} held-out targets as Ray tasks: "
                 + ", ".join(f"{name} ({heldout[name].label()})" for name in names))
    for result, name in zip(each(one, list(zip(policies, names)), ray_address, "evaluation of", names), names):
        result.name = name
        results.append(result)
    # a selection over the whole space (test360, val360, ...) is also reported per quadrant; the front-only
    # default (test) keeps its output exactly as it was
    per_quadrant = spans_space(episodes) or selection.endswith("360")
    if per_quadrant:
        for r in results:
            r.summary.update(space_summary(r.per_episode, episodes))
    moved = measure_kinematics(policies, names, episodes, results, progress, ray_address) if kinematics else []
    row_rules = {ground_truth_name(rule): rule for rule in rules}
    row_rules.update({name: policy_rule(policy) for policy, name in zip(policies, names)})
    paths = write_tables({r.name: r.summary for r in results}, out_dir, synthetic=ds.synthetic, horizon=horizon,
                         heldout={name: status.to_dict() for name, status in heldout.items()}, selection=selection,
                         rules=row_rules)
    if per_quadrant:
        write_quadrant_table({r.name: r.summary for r in results}, paths["markdown"], selection)
    if moved:
        paths.update(write_kinematics(moved, {r.name: (r.summary["kinematics"], r.summary["kinematics_info"])
                                              for r in results if "kinematics" in r.summary},
                                      out_dir, selection, ds.synthetic))
        markdown = paths["markdown"]
        write_text_atomic(markdown, markdown.read_text() + "\nTable II's rows (kinematics, measured like the "
                          "recordings): see [kinematics.md](kinematics.md), figure kinematics.png.\n")
    curves = {r.name: r.curves for r in results}
    paths["figure"] = plot_reward_curves(curves, [ep.label for ep in episodes], 1.0 / CONTROL_HZ,
                                         out_dir / "reward_curves.png")
    return Evaluation(episodes, results, paths, heldout)
