"""The tracking term (sim.reward.w_tracking): in AMP mode, DeepMimic's imitation reward against the episode's clip, paid
only while the env points at that clip's own target, where the recorded movement is the right one."""

import re

import numpy as np
import pytest

from deixis.errors import DeixisError
from deixis.sim import PointingVecEnv, SimConfig
from deixis.sim.demo_clips import pointing_clip

W_TRACKING = 0.25


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2, abduction=0.5)]


def amp_env(clips, w_tracking):
    config = SimConfig().with_updates(mode="amp", w_task=0.5, w_precision=0.3, amp_episode_seconds=2.0, target_source="clip",
                       w_tracking=w_tracking)
    return PointingVecEnv(2, clips, config, autoreset=False)


def track(env, steps, options, seed=3):
    """PD-track the reference from ``options``' reset; each step's (reward, info)."""
    env.reset(seed=seed, options=options)
    return [env.step(env.reference_tracking_action())[1::3] for _ in range(steps)]


def test_it_pays_the_imitation_reward_on_the_clips_own_target(clips):
    options = {"clip": [0, 1], "init": "start"}
    plain, tracked = track(amp_env(clips, 0.0), 12, options), track(amp_env(clips, W_TRACKING), 12, options)
    for (r0, i0), (r1, i1) in zip(plain, tracked):
        np.testing.assert_array_equal(i0["reward_pointing"], i1["reward_pointing"])  # the same motion
        np.testing.assert_array_equal(i0["reward_imitation"], 0.0)  # off by default: AMP's style comes from D
        assert np.all(i1["reward_imitation"] > 0.6)  # on the recorded path
        np.testing.assert_allclose(r1, r0 + W_TRACKING * i1["reward_imitation"], rtol=1e-6)


def test_it_pays_less_off_the_recorded_path(clips):
    env = amp_env(clips, W_TRACKING)
    on_path = track(env, 30, {"clip": [0, 1], "init": "start"})[-1][1]["reward_imitation"]
    env.reset(seed=3, options={"clip": [0, 1], "init": "start"})
    for _ in range(30):  # hold the rest pose while the clip raises its arm (1 s)
        _, _, _, _, info = env.step(np.zeros((2, 28)))
    assert np.all(on_path > 0.9) and np.all(info["reward_imitation"] < 0.5)


def test_a_target_that_is_not_the_clips_own_is_not_tracked(clips):
    env = amp_env(clips, W_TRACKING)
    for _, info in track(env, 6, {"clip": [0, 1], "init": "start", "target": [1.5, 0.9, 0.6]}):
        np.testing.assert_array_equal(info["reward_imitation"], 0.0)
    for _, info in track(env, 6, {"init": "rest", "target": [1.5, 0.9, 0.6], "duration": 2.0}):
        np.testing.assert_array_equal(info["reward_imitation"], 0.0)  # no clip at all


def test_a_new_goal_mid_episode_ends_the_tracking(clips):
    env = amp_env(clips, W_TRACKING)
    _, info = track(env, 6, {"clip": [0, 1], "init": "start"})[-1]
    assert np.all(info["reward_imitation"] > 0)
    env.set_goal(np.array([0.8, 0.9, 1.6]), ids=[1])
    _, _, _, _, info = env.step(env.reference_tracking_action())
    assert info["reward_imitation"][0] > 0 and info["reward_imitation"][1] == 0.0


@pytest.mark.parametrize("sim, message", [
    ({"reward": {"w_tracking": -0.1}}, "sim.reward.w_tracking must be"),
    ({"reward": {"w_tracking": "some"}}, "sim.reward.w_tracking"),
    ({"reward": {"w_trackng": 0.1}}, "unknown key sim.reward.w_trackng; allowed: w_tracking, w_task"),
    ({"goal": {"w_tracking": 0.1}}, "unknown key sim.goal.w_tracking (it belongs in sim.reward); allowed:"),
    ({"mode": "amp", "w_imitation": 0.5, "reward": {"w_style": 0.5}}, "sim.w_imitation and sim.reward.w_style are both given"),
])
def test_bad_tracking_weights_are_refused_in_one_line(sim, message):
    with pytest.raises(DeixisError, match=re.escape(message)) as err:
        SimConfig.from_dict(sim)
    assert "\n" not in str(err.value)


@pytest.mark.slow
def test_an_amp_run_with_the_term_trains_through_its_periodic_check(tmp_path):
    # the check replays the clips in deepmimic mode, where the term has no place (it once refused the config)
    from deixis.evaluation.training_check import TrainingCheck
    from deixis.experiments import Experiment
    from deixis.training.trainer import Trainer, reference_clips

    exp = Experiment.from_dict({
        "name": "tiny-track", "data": {"source": "demo"}, "sim": {"mode": "amp", "reward": {"w_tracking": W_TRACKING}},
        "ppo": {"actor_hidden": [32], "critic_hidden": [32], "epochs": 1, "minibatch_size": 64},
        "amp": {"hidden": [32], "batch_size": 64, "steps_per_iteration": 1, "replay_size": 1000},
        "train": {"num_envs": 4, "steps_per_iteration": 16, "total_samples": 128, "eval_every": 1,
                  "checkpoint_every": 2, "eval_episodes": 2}})
    clips = reference_clips(exp.data)
    trainer = Trainer(exp, tmp_path / "run", clips=clips, progress=False, tensorboard=False,
                      evaluate=TrainingCheck(exp, clips))
    trainer.train()
    assert len(trainer.counters.evaluations) == 2
    assert trainer.counters.evaluations[-1]["eval_imitation_reward"] > 0
