"""Precision aids: the precision term (a Gaussian in the pointing angle, of the rule's ray or of the observer's
reading ray) and the aim observation (the pointing ray and the direction to the target)."""

import math
import re

import numpy as np
import pytest

from deixis.body import HANDS, Pose, humanoid
from deixis.errors import DeixisError
from deixis.observer import object_angles, reading_ray
from deixis.sim import PointingVecEnv, SimConfig
from deixis.sim import rewards as rw
from deixis.sim.demo_clips import pointing_clip

H = humanoid()


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2, abduction=0.5)]


def test_precision_reward_is_one_on_target_and_exp_minus_half_one_sd_off():
    angles = np.radians([0.0, 10.0, 20.0, 90.0])
    r = rw.precision_reward(angles, 10.0)
    np.testing.assert_allclose(r[:3], [1.0, math.exp(-0.5), math.exp(-2.0)])
    assert r[3] < 1e-17
    # 5-11x steeper than the paper's reward (0.0055 per degree) from 3 to 20 degrees off
    from deixis.pointing import pointing_reward
    for deg in (3.0, 10.0, 20.0):
        a, b = np.radians([deg, deg + 1.0])
        assert rw.precision_reward(a, 10.0) - rw.precision_reward(b, 10.0) > 5 * (pointing_reward(a) - pointing_reward(b))


def rollout(clips, **sim):
    env = PointingVecEnv(4, clips, SimConfig().with_updates(mode="deepmimic", **sim))
    env.reset(seed=3, options={"clip": [0, 1, 0, 1], "init": "start"})
    out = []
    for _ in range(30):  # PD-track the references towards their apex: the angle sweeps through the near range
        _, reward, _, _, info = env.step(env.reference_tracking_action())
        out.append((reward, info))
    return env, out


def test_the_rule_ray_precision_term_adds_its_weight_times_the_gaussian_of_the_pointing_angle(clips):
    _, plain = rollout(clips)
    _, precise = rollout(clips, w_precision=0.3, precision_sd_deg=10.0)
    assert "reward_precision" not in plain[0][1]  # off by default: nothing computed, nothing logged
    for (r0, i0), (r1, i1) in zip(plain, precise):
        np.testing.assert_array_equal(i0["pointing_angle"], i1["pointing_angle"])
        want = np.exp(-0.5 * (i1["pointing_angle"] / np.radians(10.0)) ** 2)
        np.testing.assert_allclose(i1["reward_precision"], want, rtol=1e-12)
        np.testing.assert_allclose(r1, r0 + np.float32(0.3) * want, atol=1e-6)


def test_the_observer_ray_precision_term_reads_the_bayes_observers_line_from_its_viewpoint(clips):
    env, steps = rollout(clips, w_precision=0.5, precision_ray="observer", context_viewpoint="beside")
    _, info = steps[-1]
    kin = env._kinematics()
    pose = Pose(kin.body_pos, kin.body_rot, env.physics.site_pos, None)
    for e in range(env.num_envs):
        one = Pose(pose.body_pos[e:e + 1], pose.body_rot[e:e + 1], pose.site_pos[e:e + 1], None)
        origin, direction = reading_ray(one, HANDS[env.hand[e]], "bayes", "beside")
        angle = object_angles(origin, direction, env.target[e:e + 1])[0, 0]
        assert info["reward_precision"][e] == pytest.approx(float(rw.precision_reward(angle, 10.0)), abs=1e-12)
    # a different ray from the rule's (forearm) one, so a different number
    assert not np.allclose(info["reward_precision"], rw.precision_reward(info["pointing_angle"], 10.0))


def test_reading_angles_are_zero_along_the_eye_line_seen_from_behind():
    eye = np.array([0.09, 0.0, 1.5])
    target = np.array([[2.0, -0.6, 1.2], [1.5, 0.8, 2.0]])
    body = np.zeros((2, len(H.body_names), 3))
    sites = np.zeros((2, len(H.site_names), 3))
    for e, hand in enumerate(HANDS):
        d = (target[e] - eye) / np.linalg.norm(target[e] - eye)
        sites[e, H.site("eye")] = eye
        sites[e, H.site(f"{hand}_fingertip")] = eye + 0.7 * d
        body[e, H.body(f"{hand}_shoulder")] = eye + 0.1 * d + np.array([0, 0, -0.3])  # the arm line is off
    pose = Pose(body, np.broadcast_to(np.eye(3), (2, len(H.body_names), 3, 3)), sites, None)
    behind = rw.reading_angles(pose, np.arange(2), target[:, None], "behind")[:, 0]
    beside = rw.reading_angles(pose, np.arange(2), target[:, None], "beside")[:, 0]
    np.testing.assert_allclose(behind, 0.0, atol=1e-7)  # behind the shoulder: the eye-fingertip line
    assert np.all(np.degrees(beside) > 5.0)  # beside: the arm line, which misses


@pytest.mark.parametrize("rule", ["forearm", "eye_fingertip"])
def test_the_aim_observation_holds_the_two_directions_whose_angle_the_reward_scores(clips, rule):
    plain = PointingVecEnv(4, clips, SimConfig().with_updates(mode="amp", pointing_rule=rule), autoreset=False)
    env = PointingVecEnv(4, clips, SimConfig().with_updates(mode="amp", pointing_rule=rule, observe_aim=True), autoreset=False)
    assert env.layout["aim"] == slice(plain.single_observation_space.shape[0],
                                      plain.single_observation_space.shape[0] + 6)
    assert env.single_observation_space.shape[0] == plain.single_observation_space.shape[0] + 6
    obs, _ = env.reset(seed=5, options={"clip": [0, 1, 0, 1], "init": "rsi"})
    for _ in range(8):
        obs, _, _, _, info = env.step(np.zeros((4, 28)))
        aim = obs[:, env.layout["aim"]].reshape(4, 2, 3)
        np.testing.assert_allclose(np.linalg.norm(aim, axis=-1), 1.0, atol=1e-5)
        between = np.arccos(np.clip(np.sum(aim[:, 0] * aim[:, 1], axis=-1), -1, 1))
        np.testing.assert_allclose(between, info["pointing_angle"], atol=1e-4)
    # the rest of the observation is the plain env's
    obs_plain, _ = plain.reset(seed=5, options={"clip": [0, 1, 0, 1], "init": "rsi"})
    obs_aim, _ = env.reset(seed=5, options={"clip": [0, 1, 0, 1], "init": "rsi"})
    np.testing.assert_array_equal(obs_aim[:, :obs_plain.shape[1]], obs_plain)


@pytest.mark.parametrize("changes, message", [
    ({"observe_aim": "yes"}, "sim.observation.observe_aim"),
    ({"w_precision": -0.1}, "sim.reward.w_precision must be a finite number >= 0"),
    ({"w_precision": math.nan}, "sim.reward.w_precision must be a finite number"),
    ({"precision_sd_deg": 0}, "sim.reward.precision_sd_deg must be"),
    ({"precision_sd_deg": 120}, "sim.reward.precision_sd_deg must be"),
    ({"precision_ray": "arm"}, "sim.reward.precision_ray must be one of rule, observer, got 'arm'"),
])
def test_bad_precision_values_are_refused_in_one_line(changes, message):
    with pytest.raises(DeixisError, match=re.escape(message)) as err:
        SimConfig().with_updates(**changes)
    assert "\n" not in str(err.value)
