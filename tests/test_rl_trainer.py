"""The trainer: resuming gives exactly the uninterrupted run; checkpoints and policy files round-trip."""

import json
import os
import signal

import numpy as np
import pytest
import torch
import yaml

from deixis.cli import main
from deixis.errors import DeixisError
from deixis.evaluation.training_check import TrainingCheck
from deixis.experiments import Experiment
from deixis.rl.policy import load_policy
from deixis.training.trainer import Trainer, reference_clips


def tiny(mode="deepmimic", iterations=4):
    d = {"name": f"tiny-{mode}", "data": {"source": "demo"}, "sim": {"mode": mode},
         "ppo": {"actor_hidden": [32], "critic_hidden": [32], "epochs": 2, "minibatch_size": 128},
         "amp": {"hidden": [32], "batch_size": 64, "steps_per_iteration": 2, "replay_size": 1000},
         "train": {"num_envs": 4, "steps_per_iteration": 16, "total_samples": 64 * iterations, "eval_every": 2,
                   "checkpoint_every": 2, "eval_episodes": 2}}
    return Experiment.from_dict(d)


def checked_trainer(exp, out, cls=Trainer):
    """A trainer wired as ``deixis train`` wires it: with the deterministic check from deixis.evaluation."""
    clips = reference_clips(exp.data)
    return cls(exp, out, clips=clips, progress=False, tensorboard=False, evaluate=TrainingCheck(exp, clips))


def params(trainer):
    out = {f"actor.{k}": v for k, v in trainer.ppo.actor.state_dict().items()}
    out.update({f"critic.{k}": v for k, v in trainer.ppo.critic.state_dict().items()})
    if trainer.amp is not None:
        out.update({f"disc.{k}": v for k, v in trainer.amp.discriminator.state_dict().items()})
    return out


@pytest.mark.parametrize("mode", ["deepmimic", "amp"])
@pytest.mark.slow
def test_resume_equals_uninterrupted_run(tmp_path, mode):
    straight = checked_trainer(tiny(mode, 4), tmp_path / "straight")
    straight.train()

    first = checked_trainer(tiny(mode, 2), tmp_path / "split")
    first.train()
    torch.manual_seed(999)  # a fresh process would not share the RNG state: resume must restore it
    np.random.seed(999)
    second = checked_trainer(tiny(mode, 4), tmp_path / "split")
    second.train(resume=True)

    assert second.counters.iteration == straight.counters.iteration == 4
    assert second.counters.samples == straight.counters.samples
    a, b = params(straight), params(second)
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key
    assert np.array_equal(straight.ppo.obs_normalizer.mean, second.ppo.obs_normalizer.mean)
    assert straight.counters.history == second.counters.history
    assert len(straight.counters.evaluations) == 2  # every 2 iterations, deterministic, no RNG touched
    def numbers(evaluations):  # the wall-clock time each was taken at is the one thing that may differ
        return [{k: v for k, v in e.items() if k != "wall_seconds"} for e in evaluations]

    assert numbers(straight.counters.evaluations) == numbers(second.counters.evaluations)
    # ...and training did change the policy.
    fresh = params(checked_trainer(tiny(mode), tmp_path / "fresh"))
    assert not torch.equal(a["actor.mean_net.0.weight"], fresh["actor.mean_net.0.weight"])


def test_update_uses_its_own_torch_threads_and_the_rollout_keeps_one(tmp_path, monkeypatch):
    import deixis.training.trainer as trainer_module

    seen = {}
    collect, update = trainer_module.collect_rollout, trainer_module.PPO.update

    def spy_collect(*args, **kwargs):
        seen["rollout"] = torch.get_num_threads()
        return collect(*args, **kwargs)

    def spy_update(self, *args, **kwargs):
        seen["update"] = torch.get_num_threads()
        return update(self, *args, **kwargs)

    monkeypatch.setattr(trainer_module, "collect_rollout", spy_collect)
    monkeypatch.setattr(trainer_module.PPO, "update", spy_update)
    previous = torch.get_num_threads()
    try:
        exp = tiny()
        exp.train.update_threads = 2
        trainer = checked_trainer(exp, tmp_path / "run")
        trainer.iterate()
        assert seen == {"rollout": 1, "update": 2}
        assert torch.get_num_threads() == 1  # back to the rollout's count for the next iteration
    finally:
        torch.set_num_threads(previous)


def full_width(mode, nthread, update_threads, iterations=2):
    """The tiny experiment with the bundled configs' network widths and batch sizes (PPO 512x256, minibatch 512;
    discriminator 1024x512, batch 512), where torch's kernels are big enough to split over threads."""
    exp = tiny(mode)
    exp.sim = exp.sim.with_updates(nthread=nthread)
    exp.train.num_envs, exp.train.steps_per_iteration = 8, 64
    exp.train.total_samples = 512 * iterations
    exp.train.update_threads = update_threads
    exp.ppo.actor_hidden = exp.ppo.critic_hidden = [512, 256]
    exp.ppo.minibatch_size = 512
    exp.amp.hidden, exp.amp.batch_size = [1024, 512], 512
    return exp


@pytest.mark.parametrize("mode", ["deepmimic", "amp"])
@pytest.mark.slow
def test_thread_counts_mujoco_none_update_only_the_last_bits(tmp_path, mode):
    """MuJoCo's thread count (sim.physics.nthread) does not change a run at all; the update's torch thread count
    (train.update_threads) does, in the float32 rounding only (torch's kernels split their sums by thread)."""
    previous = torch.get_num_threads()
    try:
        runs = {}
        for nthread, update_threads in [(1, 1), (2, 1), (1, 2)]:
            trainer = checked_trainer(full_width(mode, nthread, update_threads), tmp_path / f"{nthread}-{update_threads}")
            trainer.train()
            runs[nthread, update_threads] = trainer
    finally:
        torch.set_num_threads(previous)
    base, mujoco2, update2 = (params(runs[k]) for k in [(1, 1), (2, 1), (1, 2)])
    assert all(torch.equal(base[k], mujoco2[k]) for k in base)  # bit-identical
    assert runs[1, 1].counters.history == runs[2, 1].counters.history
    assert ([{k: v for k, v in e.items() if k != "wall_seconds"} for e in runs[1, 1].counters.evaluations]
            == [{k: v for k, v in e.items() if k != "wall_seconds"} for e in runs[2, 1].counters.evaluations])
    # Two update threads: the same run up to rounding (on the 2-core x86 machine: parameters differ by up to
    # 2e-8 (PPO) / 1e-7 (discriminator) after 2-3 iterations, so runs are not bit-identical across update_threads).
    assert all(torch.allclose(base[k], update2[k], rtol=0, atol=1e-5) for k in base)

@pytest.mark.slow
def test_policy_file_reproduces_the_trained_actor(tmp_path):
    trainer = checked_trainer(tiny(), tmp_path / "run")
    summary = trainer.train()
    assert {"eval_imitation_reward", "eval_pointing_reward", "eval_fall_rate"} <= summary.keys()
    policy = load_policy(tmp_path / "run" / "policy.pt")
    obs, _ = trainer.env.reset(seed=3)
    expected, *_ = trainer.ppo.act(obs, deterministic=True)
    assert np.allclose(policy.act(obs), np.clip(expected.numpy(), -1, 1), atol=1e-6)
    assert policy.obs_layout["phase"] == trainer.env.layout["phase"]
    assert policy.sim_config["mode"] == "deepmimic"
    assert np.asarray(policy.meta["train_targets"]).shape == (2, 3)  # the two demo clips' targets
    with pytest.raises(DeixisError, match="not a deixis policy file"):
        torch.save({"something": 1}, tmp_path / "other.pt")
        load_policy(tmp_path / "other.pt")
    with pytest.raises(DeixisError, match="no such policy file"):
        load_policy(tmp_path / "missing.pt")


@pytest.mark.slow
def test_without_a_check_the_trainer_only_trains(tmp_path):
    calls = []
    summary = Trainer(tiny(iterations=2), tmp_path / "bare", progress=False, tensorboard=False).train()
    assert summary["iterations"] == 2 and summary["eval_history"] == [] and "eval_imitation_reward" not in summary
    Trainer(tiny(iterations=2), tmp_path / "spy", progress=False, tensorboard=False,
            evaluate=lambda policy: calls.append(policy.name) or {"eval_x": 1.0}).train()
    assert calls == ["tiny-deepmimic", "tiny-deepmimic"]  # at eval_every = 2, and at the end


def train_with_checks(out, checks):
    """Train the tiny experiment 6 iterations, its periodic and final checks returning ``checks`` in turn."""
    results = iter(checks)
    return Trainer(tiny(iterations=6), out, progress=False, tensorboard=False,
                   evaluate=lambda policy: next(results)).train()


@pytest.mark.slow
def test_the_best_check_on_the_held_out_split_is_kept_as_policy_best(tmp_path):
    # checks at iterations 2, 4, 6, then the summary's final one
    summary = train_with_checks(tmp_path / "run", [{"heldout_r_max": [r, 0.05], "heldout_split": "val"}
                                                   for r in (0.30, 0.50, 0.40, 0.20)])
    best = load_policy(tmp_path / "run" / "policy_best.pt")
    assert best.meta["iterations"] == 4 and load_policy(tmp_path / "run" / "policy.pt").meta["iterations"] == 6
    assert summary["best_check"]["iteration"] == 4 and summary["best_check"]["heldout_r_max"] == [0.5, 0.05]
    # a retracting policy's checks rank by the share back at rest first, then by r_max (design D31)
    summary = train_with_checks(tmp_path / "retract", [
        {"heldout_r_max": [r_max, 0.05], "heldout_retracted": back, "heldout_split": "val360"}
        for r_max, back in ((0.60, 0.25), (0.55, 0.50), (0.61, 0.50), (0.62, 0.10))])
    assert summary["best_check"]["iteration"] == 6 and summary["best_check"]["heldout_r_max"] == [0.61, 0.05]
    assert summary["best_check"]["heldout_retracted"] == 0.50
    assert load_policy(tmp_path / "retract" / "policy_best.pt").meta["iterations"] == 6
    # a tempo policy's checks rank by the largest angle through the hold, then by r_max (design D42)
    summary = train_with_checks(tmp_path / "hold", [
        {"heldout_r_max": [r_max, 0.05], "heldout_hold_angle_deg": angle, "heldout_split": "val360"}
        for r_max, angle in ((0.62, 6.0), (0.60, 2.5), (0.61, 2.5), (0.63, 4.0))])
    assert summary["best_check"]["iteration"] == 6 and summary["best_check"]["heldout_hold_angle_deg"] == 2.5
    assert load_policy(tmp_path / "hold" / "policy_best.pt").meta["iterations"] == 6
    # without a held-out split there is nothing to choose on, so no such file
    Trainer(tiny(iterations=2), tmp_path / "bare", progress=False, tensorboard=False,
            evaluate=lambda policy: {"eval_x": 1.0}).train()
    assert not (tmp_path / "bare" / "policy_best.pt").exists()


@pytest.mark.slow
def test_refuses_to_overwrite_or_resume_a_different_config(tmp_path):
    checked_trainer(tiny(iterations=2), tmp_path / "run").train()
    with pytest.raises(DeixisError, match="--resume"):
        checked_trainer(tiny(iterations=2), tmp_path / "run").train()
    other = tiny(iterations=4)
    other.ppo.learning_rate = 1e-3
    with pytest.raises(DeixisError, match="ppo"):
        checked_trainer(other, tmp_path / "run").train(resume=True)


class InterruptedTrainer(Trainer):
    """Presses Ctrl-C during its second iteration."""

    def iterate(self):
        if self.counters.iteration == 1:
            os.kill(os.getpid(), signal.SIGINT)
        return super().iterate()


@pytest.mark.slow
def test_ctrl_c_saves_and_resume_matches_the_uninterrupted_run(tmp_path, capsys):
    straight = checked_trainer(tiny(iterations=4), tmp_path / "straight")
    straight.train()
    stopped = checked_trainer(tiny(iterations=4), tmp_path / "run", cls=InterruptedTrainer)
    before = signal.getsignal(signal.SIGINT)  # default_int_handler, or SIG_IGN under nohup / a background job
    result = stopped.train()
    assert result == {"interrupted": True, "iteration": 2}  # the iteration in flight was finished, then saved
    assert "--resume" in capsys.readouterr().out
    assert signal.getsignal(signal.SIGINT) is before  # the handler was restored
    resumed = checked_trainer(tiny(iterations=4), tmp_path / "run")
    resumed.train(resume=True)
    for key, value in params(straight).items():
        assert torch.equal(value, params(resumed)[key]), key


@pytest.mark.slow
def test_train_command_writes_policy_checkpoint_and_tensorboard(tmp_path, capsys):
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(tiny(iterations=2).to_dict()))
    out = tmp_path / "out"
    assert main(["train", str(config), "--out", str(out), "--no-progress", "--seed", "3"]) == 0
    assert (out / "checkpoint.pt").is_file() and (out / "policy.pt").is_file() and (out / "summary.json").is_file()
    assert any((out / "tb").iterdir())
    assert json.loads((out / "experiment.json").read_text())["train"]["seed"] == 3
    assert main(["train", str(config), "--out", str(out), "--no-progress"]) == 2  # refuses to overwrite
    assert "use --resume" in capsys.readouterr().err
    assert main(["train", "dm99", "--out", str(out)]) == 2
    assert "unknown experiment 'dm99'" in capsys.readouterr().err


@pytest.mark.slow
def test_learning_curves_plot(tmp_path):
    from deixis.training.curves import load_run_summary, plot_learning_curves

    summary = checked_trainer(tiny(iterations=2), tmp_path / "run").train()
    assert len(summary["eval_history"]) == 1
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    plot_learning_curves([load_run_summary(tmp_path / "summary.json")], tmp_path / "curves.png")
    assert (tmp_path / "curves.png").read_bytes()[:4] == b"\x89PNG"
    # For curves against time; rounded to 0.1 s, so a tiny run on a fast machine may check at 0.0.
    assert 0 <= summary["eval_history"][0]["wall_seconds"] <= summary["wall_seconds"]
    plot_learning_curves([load_run_summary(tmp_path / "summary.json")], tmp_path / "by_time.png", x_axis="minutes")
    assert (tmp_path / "by_time.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_curves_command_reads_run_folders_checkpoints_and_bundled_names(tmp_path, capsys):
    run = tmp_path / "run"
    checked_trainer(tiny(iterations=2), run).train()
    live = tmp_path / "live"  # a run still training has a checkpoint but no summary yet
    live.mkdir()
    (live / "checkpoint.pt").write_bytes((run / "checkpoint.pt").read_bytes())
    out = tmp_path / "curves.png"
    assert main(["curves", str(run), str(live), "dm32", "--x", "minutes", "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    printed = capsys.readouterr().out
    assert "run: 1 evaluations" in printed and "live: 1 evaluations" in printed and "dm32: " in printed

    assert main(["curves", str(tmp_path / "nothing"), "--out", str(tmp_path / "x.png")]) == 2
    assert "no such run folder, summary file or bundled policy" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text("{not json")
    assert main(["curves", str(tmp_path / "bad.json"), "--out", str(tmp_path / "x.png")]) == 2
    assert "not a readable summary JSON" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


@pytest.mark.slow
def test_time_budget_stops_early_with_a_saved_policy_and_summary(tmp_path, capsys):
    trainer = checked_trainer(tiny(iterations=6), tmp_path / "run")
    summary = trainer.train(max_minutes=1e-9)  # spent after the first iteration
    assert summary["iterations"] == 1 and summary["stopped_by"].startswith("time budget")
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["iterations"] == 1
    resumed = checked_trainer(tiny(iterations=6), tmp_path / "run")
    assert resumed.train(resume=True)["iterations"] == 6  # the checkpoint was written at the stop
    assert main(["train", "quick", "--minutes", "0", "--out", str(tmp_path / "q")]) == 2
    assert "--minutes must be positive" in capsys.readouterr().err


@pytest.mark.slow
def test_resumes_a_run_saved_before_an_option_existed(tmp_path):
    # A run saved by an older deixis lacks options added since (here sim.physics.pd_unclamped_damping): they read as
    # their defaults, the behaviour that run had, and the run continues; a changed value is still refused.
    from deixis.rl.checkpoint import load_checkpoint, save_checkpoint

    checked_trainer(tiny(iterations=2), tmp_path / "run").train()
    path = tmp_path / "run" / "checkpoint.pt"
    state = load_checkpoint(path)
    del state["experiment"]["sim"]["physics"]["pd_unclamped_damping"]
    save_checkpoint(path, state)
    resumed = checked_trainer(tiny(iterations=3), tmp_path / "run")
    resumed.train(resume=True)
    assert resumed.counters.iteration == 3
    changed = tiny(iterations=4)
    changed.sim = changed.sim.with_updates(pd_unclamped_damping=0.5)
    with pytest.raises(DeixisError, match="sim"):
        checked_trainer(changed, tmp_path / "run").train(resume=True)


@pytest.mark.slow
def test_resumes_a_run_whose_checkpoint_holds_the_old_flat_config(tmp_path):
    # A checkpoint written before SimConfig was nested stores sim flat, with the old w_imitation (0.7, the
    # default then) and another thread count: it resumes, silently (the suite turns the note into an error).
    from deixis.rl.checkpoint import load_checkpoint, save_checkpoint
    from deixis.sim.config import recorded

    checked_trainer(tiny(iterations=2), tmp_path / "run").train()
    path = tmp_path / "run" / "checkpoint.pt"
    state = load_checkpoint(path)
    flat = recorded(state["experiment"]["sim"])
    del flat["w_tracking"], flat["w_style"]
    state["experiment"]["sim"] = {**flat, "w_imitation": 0.7, "nthread": 2}
    save_checkpoint(path, state)
    resumed = checked_trainer(tiny(iterations=3), tmp_path / "run")
    resumed.train(resume=True)
    assert resumed.counters.iteration == 3
