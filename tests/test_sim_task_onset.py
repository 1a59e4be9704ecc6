"""The task onset (sim.reward.task_onset_s): the task's rewards pay nothing before the onset, counted from when the
movement toward the current target began; the pointing reward that evaluation measures is never gated."""

import re

import numpy as np
import pytest

from deixis.errors import DeixisError
from deixis.sim import PointingVecEnv, SimConfig
from deixis.sim.demo_clips import pointing_clip

TARGET = [1.2, -0.6, 1.3]


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2, abduction=0.5)]


def amp_env(clips, n=2, **sim):
    config = SimConfig().with_updates(mode="amp", w_task=0.5, w_precision=0.3, amp_episode_seconds=2.0, **sim)
    return PointingVecEnv(n, clips, config, autoreset=False)


def run(env, steps, options):
    env.reset(seed=1, options=options)
    out = []
    for _ in range(steps):
        _, reward, _, _, info = env.step(np.zeros((env.num_envs, 28)))
        out.append((info["time"].copy(), reward.copy(), info))
    return out


def test_from_rest_the_task_pays_nothing_before_its_onset_and_in_full_from_it(clips):
    options = {"init": "rest", "target": TARGET, "duration": 2.0}
    plain = run(amp_env(clips), 24, options)
    gated = run(amp_env(clips, task_onset_s=0.5), 24, options)
    for (time, r0, i0), (_, r1, i1) in zip(plain, gated):
        # the same motion, and the same pointing reward and angle reported, gate or not
        np.testing.assert_array_equal(i0["reward_pointing"], i1["reward_pointing"])
        np.testing.assert_array_equal(i0["pointing_angle"], i1["pointing_angle"])
        if time[0] < 0.5 - 1e-9:
            np.testing.assert_array_equal(r1, 0.0)
            assert np.all(r0 > 0.05)  # what the gate withheld
        else:
            np.testing.assert_array_equal(r1, r0)
    assert sum(t[0] >= 0.5 - 1e-9 for t, _, _ in gated) == 24 - 14  # paid from the 15th step (0.5 s) on


def test_a_clips_own_target_counts_from_the_clips_start_and_a_new_target_from_the_reset(clips):
    env = amp_env(clips, task_onset_s=0.5, target_source="clip")
    # from the clip's frame 0, its own target waits for the onset like a rest start
    env.reset(seed=2, options={"clip": [0, 1], "init": "start"})
    _, reward, _, _, _ = env.step(np.zeros((2, 28)))
    np.testing.assert_array_equal(reward, 0.0)
    # from a random phase: the movement began at the clip's frame 0, before this reset
    env.reset(seed=0, options={"clip": [0, 1], "init": "rsi"})
    started = env.ref_time.copy()
    np.testing.assert_allclose(env.movement_start, -started)
    assert started.min() < 0.4 and started.max() >= 0.5  # the seed puts one env before the onset, one past it
    _, reward, _, _, _ = env.step(np.zeros((2, 28)))
    np.testing.assert_array_equal(reward > 0, started + env.control_dt >= 0.5 - 1e-9)
    # a target given at the reset: its movement begins at the reset, whatever the clip's phase
    env.reset(seed=2, options={"clip": [0, 1], "init": "rsi", "target": TARGET})
    np.testing.assert_array_equal(env.movement_start, 0.0)
    _, reward, _, _, _ = env.step(np.zeros((2, 28)))
    np.testing.assert_array_equal(reward, 0.0)


def test_a_new_goal_mid_episode_restarts_the_onset(clips):
    env = amp_env(clips, task_onset_s=0.2)
    run(env, 10, {"init": "rest", "target": TARGET, "duration": 2.0})  # 0.33 s: paid
    _, reward, _, _, _ = env.step(np.zeros((2, 28)))
    assert np.all(reward > 0)
    env.set_goal(np.array([0.8, 0.9, 1.6]), ids=[1])
    _, reward, _, _, _ = env.step(np.zeros((2, 28)))
    assert reward[0] > 0 and reward[1] == 0.0  # env 1 moves toward its new target from now on
    for _ in range(5):
        _, reward, _, _, _ = env.step(np.zeros((2, 28)))
    assert reward[1] > 0  # 0.2 s later it is paid again


def test_the_onset_gates_legibility_too(clips):
    options = {"init": "rest", "target": TARGET, "duration": 2.0}
    gated = run(amp_env(clips, task_onset_s=0.3, context_objects=2, w_legibility=0.4), 12, options)
    for time, reward, info in gated:
        assert info["reward_legibility"].min() > 0  # still computed and logged
        assert np.all(reward == 0.0) == (time[0] < 0.3 - 1e-9)


@pytest.mark.parametrize("value, message", [(-0.1, "sim.reward.task_onset_s must be"), (11.0, "sim.reward.task_onset_s must be"),
                                            ("soon", "sim.reward.task_onset_s")])
def test_bad_onsets_are_refused_in_one_line(value, message):
    with pytest.raises(DeixisError, match=re.escape(message)) as err:
        SimConfig().with_updates(**{"task_onset_s": value})
    assert "\n" not in str(err.value)
