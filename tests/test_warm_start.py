"""train.init_policy: a run starts from a trained policy, acting exactly as it did; an observation the policy did
not have comes in at weight 0; the policy's training targets stay training targets; mismatches are refused."""

import dataclasses

import numpy as np
import pytest
import torch

from deixis.errors import DeixisError
from deixis.experiments import Experiment
from deixis.rl.policy import load_policy
from deixis.training.trainer import Trainer, reference_clips
from deixis.training.warm_start import column_map, warm_start
from test_rl_trainer import tiny as tiny_experiment


WITHDRAWING = {"observe_withdrawal": True, "withdraw_fraction": 0.5, "withdraw_after_s": (0.3, 0.6)}


def tiny(withdrawing: bool = False) -> Experiment:
    """The trainer tests' tiny AMP experiment (128 samples), with the withdrawal cue where asked."""
    exp = tiny_experiment("amp", iterations=2)
    return dataclasses.replace(exp, sim=exp.sim.with_updates(**WITHDRAWING)) if withdrawing else exp


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A policy trained a few iterations without the withdrawal cue, with statistics that are not the defaults."""
    out = tmp_path_factory.mktemp("base")
    exp = tiny()
    trainer = Trainer(exp, out, clips=reference_clips(exp.data), progress=False, tensorboard=False)
    trainer.train()
    return out / "policy.pt"


def test_a_warm_started_run_acts_as_its_policy_did_with_the_new_cue_at_weight_zero(trained, tmp_path):
    exp = tiny(withdrawing=True)
    exp = dataclasses.replace(exp, train=dataclasses.replace(exp.train, init_policy=str(trained)))
    trainer = Trainer(exp, tmp_path / "warm", clips=reference_clips(exp.data), progress=False, tensorboard=False)
    source = load_policy(trained)
    record = warm_start(trainer.ppo, trainer.env.layout, str(trained))
    bit = trainer.env.layout["target_withdrawn"]
    assert bit.stop == source.obs_size + 1  # the new cue is appended
    obs, _ = trainer.env.reset(seed=3)
    obs = obs.astype(np.float64)
    for withdrawn in (0.0, 1.0):  # whatever the cue says, the first iteration acts as the policy did
        obs[:, bit] = withdrawn
        with torch.no_grad():
            new = trainer.ppo.actor(torch.as_tensor(trainer.ppo.obs_normalizer.normalize(obs))).numpy()
        np.testing.assert_allclose(new, source.act(obs[:, :bit.start]), atol=1e-6)
    assert trainer.ppo.actor.mean_net[0].weight[:, bit.start].abs().max() == 0
    assert np.abs(source.act(obs[:, :bit.start])).max() > 1e-3  # a policy that moves, so the check can fail
    np.testing.assert_array_equal(trainer.ppo.obs_normalizer.mean[:bit.start], source.normalizer.mean)
    assert (trainer.ppo.obs_normalizer.mean[bit], trainer.ppo.obs_normalizer.var[bit]) == (0.0, 1.0)
    assert record["samples"] == source.meta["samples"] == 128
    # a fixed action std is the experiment's setting, not the policy's
    wider = dataclasses.replace(exp, ppo=dataclasses.replace(exp.ppo, init_std=0.1))
    noisy = Trainer(wider, tmp_path / "noisy", clips=reference_clips(exp.data), progress=False, tensorboard=False)
    warm_start(noisy.ppo, noisy.env.layout, str(trained))
    assert torch.allclose(noisy.ppo.actor.log_std.exp(), torch.full((28,), 0.1))
    assert torch.allclose(trainer.ppo.actor.log_std, source.actor.log_std)
    assert len(record["sha256"]) == 64 and record["experiment"] == "tiny-amp"


def test_the_cue_weights_learn_from_the_withdrawn_states_and_leave_the_standing_ones_alone(trained, tmp_path):
    """The cue reads 1 after the withdrawal: the states where the policy must change are the ones whose gradient
    reaches the cue's weights, and a standing target's states (cue 0) cannot move them (design D31)."""
    exp = tiny(withdrawing=True)
    trainer = Trainer(exp, tmp_path / "warm", clips=reference_clips(exp.data), progress=False, tensorboard=False)
    warm_start(trainer.ppo, trainer.env.layout, str(trained))
    bit = trainer.env.layout["target_withdrawn"]
    obs, _ = trainer.env.reset(seed=3)
    first = trainer.ppo.actor.mean_net[0].weight
    grads = {}
    for withdrawn in (0.0, 1.0):
        obs = obs.astype(np.float64)
        obs[:, bit] = withdrawn
        trainer.ppo.actor.zero_grad()
        trainer.ppo.actor(torch.as_tensor(trainer.ppo.obs_normalizer.normalize(obs))).square().sum().backward()
        grads[withdrawn] = first.grad[:, bit.start].abs().max().item()
    assert grads[0.0] == 0.0 and grads[1.0] > 1e-4


def test_the_run_records_where_it_started_and_keeps_the_policys_training_targets(trained, tmp_path):
    exp = tiny(withdrawing=True)
    exp = dataclasses.replace(exp, train=dataclasses.replace(exp.train, init_policy=str(trained)))
    trainer = Trainer(exp, tmp_path / "warm", clips=reference_clips(exp.data), progress=False, tensorboard=False)
    trainer.train()
    warm = load_policy(tmp_path / "warm" / "policy.pt")
    assert warm.meta["training"]["init_policy"]["policy"] == str(trained)
    inherited = load_policy(trained).meta["train_targets"]
    assert inherited and all(t in warm.meta["train_targets"] for t in inherited)
    # resuming keeps it (the checkpoint holds the record), and does not load the policy again
    more = dataclasses.replace(exp, train=dataclasses.replace(exp.train, total_samples=192))
    again = Trainer(more, tmp_path / "warm", clips=reference_clips(exp.data), progress=False, tensorboard=False)
    again.train(resume=True)
    assert again.record["init_policy"]["sha256"] == warm.meta["training"]["init_policy"]["sha256"]


def test_a_policy_that_observes_what_the_experiment_does_not_is_refused(trained, tmp_path):
    with pytest.raises(DeixisError, match="observes 'target_present', which this experiment does not"):
        column_map({"state": [0, 10], "target_present": [10, 11]}, {"state": slice(0, 10)}, "here")
    with pytest.raises(DeixisError, match="'state' is 10 wide, this experiment's 12"):
        column_map({"state": [0, 10]}, {"state": slice(0, 12)}, "here")
    wider = Experiment.from_dict({**tiny(withdrawing=True).to_dict(), "ppo": {**tiny().to_dict()["ppo"],
                                                                         "actor_hidden": [16]}})
    trainer = Trainer(wider, tmp_path / "w", clips=reference_clips(wider.data), progress=False, tensorboard=False)
    with pytest.raises(DeixisError, match=r"its network \(32 ELU, 28 actions\) is not this experiment's \(16 ELU"):
        warm_start(trainer.ppo, trainer.env.layout, str(trained))


def test_a_missing_starting_policy_stops_the_run_before_its_folder_exists(tmp_path):
    exp = tiny(withdrawing=True)
    exp = dataclasses.replace(exp, train=dataclasses.replace(exp.train, init_policy=str(tmp_path / "none.pt")))
    trainer = Trainer(exp, tmp_path / "run", clips=reference_clips(exp.data), progress=False, tensorboard=False)
    with pytest.raises(DeixisError, match="no such policy file"):
        trainer.train()
    assert not (tmp_path / "run").exists()


def test_a_policy_that_learnt_the_old_cue_is_refused_in_one_line(trained, tmp_path):
    """Before the cue read 1 once withdrawn it read 1 while the target stood (layout name target_present): such a
    policy would see the opposite of what it learnt, so loading it says so instead."""
    state = torch.load(trained, map_location="cpu", weights_only=True)
    layout = state["meta"]["obs_layout"]
    stop = max(b for _, b in layout.values())
    state["meta"]["obs_layout"] = {**layout, "target_present": [stop, stop + 1]}
    old = tmp_path / "old-cue.pt"
    torch.save(state, old)
    with pytest.raises(DeixisError, match="observes the withdrawal cue of an older deixis") as err:
        load_policy(old)
    assert "\n" not in str(err.value)
    assert load_policy(trained).obs_size == stop  # the file it came from still loads


def test_a_critic_warm_up_holds_the_actor_and_trains_the_critic_and_discriminator_first(trained, tmp_path):
    exp = tiny()
    exp = dataclasses.replace(exp, train=dataclasses.replace(exp.train, init_policy=str(trained), total_samples=64 * 3,
                                                             critic_warmup_iterations=2),
                              ppo=dataclasses.replace(exp.ppo, desired_kl=1e-6))  # an adaptive step that would move
    trainer = Trainer(exp, tmp_path / "warm", clips=reference_clips(exp.data), progress=False, tensorboard=False)
    from deixis.training.warm_start import warm_start as start

    trainer.record = {**trainer.record, "init_policy": start(trainer.ppo, trainer.env.layout, str(trained))}
    actor0 = {k: v.clone() for k, v in trainer.ppo.actor.state_dict().items()}
    critic0 = {k: v.clone() for k, v in trainer.ppo.critic.state_dict().items()}
    disc0 = {k: v.clone() for k, v in trainer.amp.discriminator.state_dict().items()}
    lr0 = trainer.ppo.optimizer.param_groups[0]["lr"]
    for _ in range(2):
        trainer.iterate()
    assert all(torch.equal(actor0[k], v) for k, v in trainer.ppo.actor.state_dict().items())
    assert not all(torch.equal(critic0[k], v) for k, v in trainer.ppo.critic.state_dict().items())
    assert not all(torch.equal(disc0[k], v) for k, v in trainer.amp.discriminator.state_dict().items())
    assert trainer.ppo.optimizer.param_groups[0]["lr"] == lr0  # the adaptive step is not fed a frozen actor's KL
    trainer.iterate()  # the third iteration: the actor learns
    assert not all(torch.equal(actor0[k], v) for k, v in trainer.ppo.actor.state_dict().items())


@pytest.mark.parametrize("mode", ["freeze", "continue"])
def test_a_warm_starts_observation_statistics_stay_the_policys_unless_asked_to_go_on(trained, tmp_path, mode):
    """A policy's actions are a function of its observation statistics: frozen (the default), iterations leave them
    exactly as the policy had them, so the policy acts as it did with no gradient; "continue" updates them."""
    exp = tiny()
    assert exp.train.init_normalizer == "freeze"
    exp = dataclasses.replace(exp, train=dataclasses.replace(exp.train, init_policy=str(trained), total_samples=64 * 2,
                                                             critic_warmup_iterations=2, init_normalizer=mode))
    trainer = Trainer(exp, tmp_path / mode, clips=reference_clips(exp.data), progress=False, tensorboard=False)
    source = load_policy(trained)
    trainer.train()  # the trainer's own warm start, then two iterations with the actor held
    norm = trainer.ppo.obs_normalizer
    if mode == "freeze":
        np.testing.assert_array_equal(norm.mean, source.normalizer.mean)
        np.testing.assert_array_equal(norm.var, source.normalizer.var)
        obs, _ = trainer.env.reset(seed=5)
        with torch.no_grad():
            acted = trainer.ppo.actor(torch.as_tensor(norm.normalize(obs.astype(np.float64)))).numpy()
        np.testing.assert_allclose(acted, source.act(obs), atol=1e-6)
    else:
        assert not np.array_equal(norm.mean, source.normalizer.mean)


def test_an_unknown_init_normalizer_is_refused_in_one_line():
    exp = tiny().to_dict()
    exp["train"]["init_normalizer"] = "thaw"
    with pytest.raises(DeixisError, match="train.init_normalizer"):
        Experiment.from_dict(exp, "bad.yaml")
