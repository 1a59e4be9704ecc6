"""Seeds and grids (`deixis train --seeds`, `deixis tune`): runs on a real local Ray cluster, resumed after a
killed worker bit-identically, the same as one after another, and summarised with their spread."""

import json
import os
import signal
import sys
import threading
import time

import numpy as np
import pytest
import torch
import yaml

from deixis.cli import main
from deixis.errors import DeixisError
from deixis.evaluation.protocol import seed_stats
from deixis.multirun import WORKER_FILE, parse_grid, parse_seeds, with_settings
from deixis.rl.checkpoint import load_checkpoint
from deixis.rl.policy import load_policy


def tiny_config(path, iterations=24):
    """A config small enough to train in a few seconds on the demo clips, with checks to draw curves from."""
    d = {"name": "tiny", "data": {"source": "demo"}, "sim": {"mode": "deepmimic", "physics": {"nthread": 0}},
         "ppo": {"actor_hidden": [32], "critic_hidden": [32], "epochs": 1, "minibatch_size": 128},
         "train": {"num_envs": 4, "steps_per_iteration": 16, "total_samples": 64 * iterations, "eval_every": 4,
                   "checkpoint_every": 2, "eval_episodes": 2}}
    path.write_text(yaml.safe_dump(d))
    return path


def test_seeds_and_grids_parse_and_refuse_bad_input():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("3,0-1,3") == [3, 0, 1]
    for bad in ("a", "4-2", "-1", "1-"):
        with pytest.raises(DeixisError, match="--seeds"):
            parse_seeds(bad)
    points = parse_grid(["ppo.learning_rate=1e-4,3e-4", "ppo.actor_hidden=[64,64],[32]"])
    assert [{k: v for k, (_, v) in p.items()} for p in points] == [
        {"ppo.learning_rate": 1e-4, "ppo.actor_hidden": [64, 64]}, {"ppo.learning_rate": 1e-4, "ppo.actor_hidden": [32]},
        {"ppo.learning_rate": 3e-4, "ppo.actor_hidden": [64, 64]}, {"ppo.learning_rate": 3e-4, "ppo.actor_hidden": [32]}]
    for bad, message in (("ppo.learning_rate", "SECTION.KEY=V1,V2"), ("train.seed=1,2", "--seeds")):
        with pytest.raises(DeixisError, match=message):
            parse_grid([bad])
    from deixis.experiments import load_experiment

    exp = load_experiment("quick")
    assert with_settings(exp, {"ppo.learning_rate": 1e-3}, "x").ppo.learning_rate == 1e-3
    with pytest.raises(DeixisError, match="not a setting"):
        with_settings(exp, {"ppo.learning_rat": 1e-3}, "x")
    with pytest.raises(DeixisError, match="learning_rate"):
        with_settings(exp, {"ppo.learning_rate": "fast"}, "x")


def test_seed_stats_give_the_student_t_interval_of_the_mean():
    s = seed_stats([0.50, 0.54, 0.58])
    assert s["mean"] == pytest.approx(0.54) and s["sd"] == pytest.approx(0.04) and s["n"] == 3
    half = 4.302652729911275 * 0.04 / np.sqrt(3)  # t(0.975, 2)
    assert s["ci95"] == pytest.approx([0.54 - half, 0.54 + half])
    assert seed_stats([0.5])["ci95"] is None


def test_seeds_without_ray_run_one_after_another_and_say_so(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the cluster extra were not installed
    config = tiny_config(tmp_path / "tiny.yaml", iterations=2)
    out = tmp_path / "runs"
    assert main(["train", str(config), "--seeds", "0-1", "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "Ray is not installed" in printed and "one after another" in printed
    summary = json.loads((out / "runs.json").read_text())
    assert [r["seed"] for r in summary["runs"]] == [0, 1]
    assert summary["metrics"]["eval_imitation_reward"]["n"] == 2
    assert (out / "curves.png").read_bytes()[:4] == b"\x89PNG"
    # A second start refuses to train over the runs; --ray needs Ray.
    assert main(["train", str(config), "--seeds", "0-1", "--out", str(out), "--no-progress"]) == 2
    assert "already holds a run; use --resume" in capsys.readouterr().err
    assert main(["train", str(config), "--seeds", "0", "--ray", "host:6379", "--out", str(tmp_path / "x")]) == 2
    assert "Ray is not installed" in capsys.readouterr().err
    assert main(["train", str(config), "--seed", "1", "--seeds", "0-1"]) == 2
    assert "not both" in capsys.readouterr().err


def test_a_cluster_address_nothing_answers_at_is_refused_in_one_line(tmp_path, capsys):
    pytest.importorskip("ray", reason="the cluster extra (pip install 'deixis[cluster]') is not installed")
    config = tiny_config(tmp_path / "tiny.yaml", iterations=2)
    out = tmp_path / "runs"
    assert main(["train", str(config), "--seeds", "0", "--ray", "127.0.0.1:1", "--out", str(out)]) == 2
    assert "--ray 127.0.0.1:1: nothing answers there" in capsys.readouterr().err
    assert not (out / "seed0").exists()


@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray", reason="the cluster extra (pip install 'deixis[cluster]') is not installed")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
    yield ray
    ray.shutdown()


def _kill_worker_after_first_checkpoint(run, killed):
    """Kill the process training ``run`` once its first checkpoint is on disk (as a node failure would)."""
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        if (run / "checkpoint.pt").is_file() and (run / WORKER_FILE).is_file():
            pid = json.loads((run / WORKER_FILE).read_text())["pid"]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
            return
        time.sleep(0.01)


def _trained_state(run):
    ckpt = load_checkpoint(run / "checkpoint.pt")
    evaluations = [{k: v for k, v in e.items() if k != "wall_seconds"} for e in ckpt["counters"]["evaluations"]]
    return ckpt["ppo"], ckpt["counters"]["history"], evaluations, load_policy(run / "policy.pt")


def _assert_same_tensors(a, b, where=""):
    if isinstance(a, torch.Tensor):
        assert torch.equal(a, b), where
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            _assert_same_tensors(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, (list, tuple)):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same_tensors(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert np.array_equal(a, b), where
    else:
        assert a == b, where


@pytest.mark.slow
def test_seeds_on_ray_survive_a_killed_worker_bit_identically(tmp_path, ray_cluster, capsys):
    config = tiny_config(tmp_path / "tiny.yaml")
    alone = tmp_path / "alone"  # one worker: this process, one run after another
    assert main(["train", str(config), "--seeds", "0-1", "--out", str(alone), "--sequential", "--no-progress"]) == 0
    on_ray = tmp_path / "ray"
    killed: list[int] = []
    watcher = threading.Thread(target=_kill_worker_after_first_checkpoint, args=(on_ray / "seed1", killed))
    watcher.start()
    assert main(["train", str(config), "--seeds", "0-1", "--out", str(on_ray), "--no-progress"]) == 0
    watcher.join()
    assert killed, "the run finished before its worker could be killed"
    printed = capsys.readouterr().out
    assert "tiny: 2 runs" in printed and "eval_imitation_reward" in printed

    worker = json.loads((on_ray / "seed1" / WORKER_FILE).read_text())
    assert worker["resumed"] and worker["pid"] != killed[0]  # a new worker continued the checkpoint
    summary = json.loads((on_ray / "seed1" / "summary.json").read_text())
    assert len(summary["training"]["resumed"]) == 1
    assert summary["iterations"] == 24
    for seed in (0, 1):  # 1 or 2 workers, killed or not: the same run, bit for bit
        ppo_a, history_a, evals_a, policy_a = _trained_state(alone / f"seed{seed}")
        ppo_b, history_b, evals_b, policy_b = _trained_state(on_ray / f"seed{seed}")
        _assert_same_tensors(ppo_a, ppo_b, f"seed{seed}.ppo")
        assert history_a == history_b and evals_a == evals_b and len(evals_a) == 6
        _assert_same_tensors(policy_a.actor.state_dict(), policy_b.actor.state_dict(), f"seed{seed}.policy")
    seeds_a = json.loads((alone / "runs.json").read_text())["metrics"]
    seeds_b = json.loads((on_ray / "runs.json").read_text())["metrics"]
    assert seeds_a == seeds_b and seeds_b["eval_imitation_reward"]["n"] == 2
    assert seeds_b["eval_imitation_reward"]["ci95"][0] <= seeds_b["eval_imitation_reward"]["mean"]

    # `deixis curves` draws the seeds' folder as one band.
    out = tmp_path / "bands.png"
    assert main(["curves", str(on_ray), "--out", str(out)]) == 0
    assert "ray: 2 runs, 6 evaluations" in capsys.readouterr().out and out.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_tune_runs_a_grid_on_ray_and_ranks_it(tmp_path, ray_cluster, capsys):
    config = tiny_config(tmp_path / "tiny.yaml", iterations=2)
    out = tmp_path / "tune"
    assert main(["tune", str(config), "--grid", "ppo.learning_rate=1e-4,1e-3", "--seeds", "0", "--out", str(out),
                 "--no-progress"]) == 0
    tune = json.loads((out / "tune.json").read_text())
    assert sorted(p["settings"]["ppo.learning_rate"] for p in tune["points"]) == [1e-4, 1e-3]
    means = [p["metrics"]["eval_imitation_reward"]["mean"] for p in tune["points"]]
    assert means == sorted(means, reverse=True)  # ranked, best first
    for value in ("1e-4", "1e-3"):
        run = out / f"ppo.learning_rate={value}" / "seed0"
        assert json.loads((run / "experiment.json").read_text())["ppo"]["learning_rate"] == float(value)
        assert (run / "policy.pt").is_file()
    capsys.readouterr()
    assert main(["curves", str(out), "--out", str(tmp_path / "c.png")]) == 0
    printed = capsys.readouterr().out
    assert "ppo.learning_rate=1e-4" in printed and "ppo.learning_rate=1e-3" in printed


def test_seed_lists_are_bounded_before_they_are_spelled_out():
    from deixis.errors import DeixisError
    from deixis.multirun import parse_seeds

    assert parse_seeds("0-2,9") == [0, 1, 2, 9]
    with pytest.raises(DeixisError, match="more than 1000 seeds"):
        parse_seeds("0-99999999")
    with pytest.raises(DeixisError, match="seeds run from 0 to 4294967295"):
        parse_seeds("4294967296")


@pytest.mark.slow
def test_evaluate_on_ray_writes_what_a_run_here_writes(tmp_path, ray_cluster, capsys):
    """`deixis evaluate --ray`: one task per policy for the rollouts, the kinematics, the referential rollouts
    and the precision per region; every number is the one a run without Ray writes."""
    common = ["dm4", "dm16", "--kinematics", "--referential", "--referential-targets", "4", "--group-targets", "2"]
    assert main(["evaluate", *common, "--out", str(tmp_path / "here")]) == 0
    assert main(["evaluate", *common, "--ray", "--out", str(tmp_path / "ray")]) == 0
    assert "2 policies on 12 held-out targets as Ray tasks" in capsys.readouterr().out
    for name in ("results.json", "groups.json"):
        assert (tmp_path / "ray" / name).read_text() == (tmp_path / "here" / name).read_text(), name
    here, there = (json.loads((tmp_path / d / "referential.json").read_text()) for d in ("here", "ray"))
    for payload in (here, there):
        payload.pop("timing_s", None)
    assert there["results"] == here["results"] and there["cue_agreement"] == here["cue_agreement"]
    # the sweep's grid in Ray tasks of 27 targets: the same angles, falls and motion as one batched rollout
    grid = ["--azimuth-step", "45", "--heights", "1.3", "--distances", "0.7,2,4,6"]  # 32 targets: 2 tasks
    assert main(["sweep", "dm4", *grid, "--out", str(tmp_path / "sweep-here")]) == 0
    assert main(["sweep", "dm4", *grid, "--ray", "--out", str(tmp_path / "sweep-ray")]) == 0
    assert "2 Ray tasks" in capsys.readouterr().out
    here, there = (json.loads((tmp_path / d / "sweep.json").read_text()) for d in ("sweep-here", "sweep-ray"))
    assert len(here["targets"]) == 32 and there["targets"] == here["targets"]


def test_evaluate_on_ray_without_ray_says_how_to_get_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    assert main(["evaluate", "dm4", "--ray", "--out", str(tmp_path / "e")]) == 2
    err = capsys.readouterr().err
    assert "Ray is not installed; pip install 'deixis[cluster]'" in err and "\n" not in err.strip()
    assert not (tmp_path / "e").exists()
