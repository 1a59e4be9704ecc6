"""The tempo request (sim.observation.observe_tempo, sim.reward.w_tempo): the policy is told the rise asked of it
and the stroke's clock, the tempo term pays the pointing angle on a minimum-jerk schedule through that rise, the
task pays from it on, and the evaluation and `generate` ask for a rise only of a policy that takes one."""

import math
import re

import numpy as np
import pytest

from deixis import cli
from deixis.errors import DeixisError
from deixis.evaluation.protocol import DEFAULT_RISE_S, policy_env
from deixis.sim import PointingVecEnv, SimConfig
from deixis.motion.profiles import minimum_jerk
from deixis.sim.demo_clips import pointing_clip

TARGET = [1.2, -0.6, 1.3]
TEMPO = dict(mode="amp", w_task=0.5, w_precision=0.3, amp_episode_seconds=2.0, observe_tempo=True, w_tempo=0.5,
             tempo_sd_deg=15.0, tempo_scale=3.0, pointing_rule="eye_fingertip")


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right", elevation=1.5)]


def test_minimum_jerk_runs_from_0_to_1_with_its_speed_peaking_half_way():
    tau = np.linspace(0.0, 1.0, 2001)
    s = minimum_jerk(tau)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0) and minimum_jerk(np.array([1.7]))[0] == 1.0
    assert tau[np.argmax(np.gradient(s, tau))] == pytest.approx(0.5, abs=1e-3)
    assert minimum_jerk(np.array([0.25]))[0] == pytest.approx(10 / 64 - 15 / 256 + 6 / 1024)


def test_the_policy_is_told_its_rise_and_the_strokes_clock(clips):
    env = PointingVecEnv(3, clips, SimConfig().with_updates(**TEMPO), autoreset=False)
    obs, _ = env.reset(seed=0, options={"init": "rest", "target": TARGET, "duration": 2.0, "rise": [0.5, 1.0, 1.5]})
    tempo = env.layout["tempo"]
    np.testing.assert_allclose(obs[:, tempo], 3.0 * np.array([[0.5, 0.0], [1.0, 0.0], [1.5, 0.0]]), atol=1e-6)
    for step in range(1, 31):
        obs, *_ = env.step(np.zeros((3, 28)))
    clock = np.minimum(1.0 / np.array([0.5, 1.0, 1.5]), 2.0)  # 30 steps = 1 s; the clock stops at 2
    np.testing.assert_allclose(obs[:, tempo][:, 1], 3.0 * clock, rtol=1e-5)
    np.testing.assert_allclose(obs[:, tempo][:, 0], 3.0 * np.array([0.5, 1.0, 1.5]), rtol=1e-6)


def test_the_tempo_term_pays_the_schedule_through_the_rise_and_the_task_only_after_it(clips):
    env = PointingVecEnv(2, clips, SimConfig().with_updates(**TEMPO), autoreset=False)
    env.reset(seed=0, options={"init": "rest", "target": TARGET, "duration": 2.0, "rise": [0.6, 1.2]})
    start = env.stroke_from.copy()
    assert np.all(start > math.radians(30))  # from rest the finger is far off the target
    for step in range(1, 50):
        _, reward, _, _, info = env.step(np.zeros((2, 28)))
        t = step / 30.0
        scheduled = start * (1.0 - minimum_jerk(t / np.array([0.6, 1.2])))
        expected = np.exp(-0.5 * ((info["pointing_angle"] - scheduled) / math.radians(15.0)) ** 2)
        np.testing.assert_allclose(info["reward_tempo"], expected, rtol=1e-6)
        during = t < np.array([0.6, 1.2]) - 1e-9
        np.testing.assert_allclose(info["reward_share_tempo"], np.where(during, 0.5 * expected, 0.0), rtol=1e-6)
        np.testing.assert_allclose(info["reward_share_task"], np.where(during, 0.0, 0.5 * info["reward_pointing"]),
                                   rtol=1e-6)


def test_a_new_goal_starts_a_new_stroke(clips):
    env = PointingVecEnv(1, clips, SimConfig().with_updates(**TEMPO), autoreset=False)
    env.reset(seed=0, options={"init": "rest", "target": TARGET, "duration": 3.0, "rise": 0.8})
    for _ in range(40):
        env.step(np.zeros((1, 28)))
    obs = env.set_goal(np.array([1.0, 0.8, 1.6]))
    assert obs[0, env.layout["tempo"]][1] == 0.0 and env.stroke_seen[0]


def test_a_rise_or_a_tempo_reward_without_the_observation_is_refused(clips):
    with pytest.raises(DeixisError, match=re.escape("needs sim.observation.observe_tempo")):
        SimConfig().with_updates(w_tempo=0.5)
    env = PointingVecEnv(1, clips, SimConfig().with_updates(mode="amp"), autoreset=False)
    with pytest.raises(DeixisError, match="reset option rise given"):
        env.reset(seed=0, options={"init": "rest", "rise": 0.8})
    with pytest.raises(DeixisError, match="rise_s"):
        SimConfig().with_updates(rise_s=(1.5, 0.5))


def test_without_the_tempo_observation_the_random_stream_is_the_one_it_always_was(clips):
    """A config that does not observe its tempo draws no rise, so its goals are what they were."""
    plain = PointingVecEnv(8, clips, SimConfig().with_updates(mode="amp", target_source="space"), autoreset=False)
    told = PointingVecEnv(8, clips, SimConfig().with_updates(mode="amp", target_source="space", observe_tempo=True),
                          autoreset=False)
    _, a = plain.reset(seed=5)
    _, b = told.reset(seed=5)
    np.testing.assert_array_equal(a["target"], b["target"])  # the rise is drawn after the goal
    _, a2 = plain.reset()
    _, b2 = told.reset()
    assert not np.array_equal(a2["target"], b2["target"])  # ... and then the streams part: it is drawn


class _TempoPolicy:
    name = "told"
    sim_config = SimConfig().with_updates(**TEMPO).to_dict()


def test_evaluation_asks_a_policy_told_its_tempo_for_the_default_rise():
    env = policy_env(_TempoPolicy(), 2)
    env.reset(seed=0, options={"init": "rest", "target": TARGET})
    np.testing.assert_array_equal(env.rise, DEFAULT_RISE_S)


def test_generate_refuses_a_rise_of_a_policy_that_takes_none(tmp_path, capsys):
    rc = cli.main(["generate", "--target", "2", "-0.9", "1.45", "--out", str(tmp_path / "g.npz"), "--policy",
                   "anywhere", "--rise", "1.0"])
    err = capsys.readouterr().err
    assert rc != 0 and "Traceback" not in err
    assert "--rise: policy anywhere takes no tempo request" in err
    assert not (tmp_path / "g.npz").exists()


def test_a_rise_outside_the_trained_ones_is_refused_and_a_csv_may_ask_one_per_row(tmp_path):
    from deixis.outputs.gestures import Request, _asked_rises, read_targets_csv

    told = _TempoPolicy()
    asked = _asked_rises(told, [Request("a", np.array(TARGET), "right", rise=1.2), Request("b", np.array(TARGET),
                                                                                            "right")])
    np.testing.assert_array_equal(asked, [1.2, DEFAULT_RISE_S])
    with pytest.raises(DeixisError, match=re.escape("--rise 2 s is outside the rises policy told trained on (0.5 to "
                                                    "1.5 s)")):
        _asked_rises(told, [Request("a", np.array(TARGET), "right", rise=2.0)])
    csv = tmp_path / "t.csv"
    csv.write_text("name,x,y,z,rise\nslow,2,-0.9,1.45,1.4\nusual,2,0.9,1.45,\n")
    rows = read_targets_csv(csv, rise=0.6)
    assert [r.rise for r in rows] == [1.4, 0.6]
    csv.write_text("name,x,y,z,rise\nslow,2,-0.9,1.45,-1\n")
    with pytest.raises(DeixisError, match="line 2: rise -1 s of 'slow' must be over 0"):
        read_targets_csv(csv)


def test_the_hold_term_pays_on_target_and_still_after_the_rise_only(clips):
    env = PointingVecEnv(2, clips, SimConfig().with_updates(**TEMPO, w_hold=0.7, hold_sd_deg=5.0,
                                                              hold_speed_sd=0.05), autoreset=False)
    env.reset(seed=0, options={"init": "rest", "target": TARGET, "duration": 2.0, "rise": [0.4, 1.2]})
    wrist = env._wrist[env.hand]
    previous = env.physics.body_pos[np.arange(2), wrist].copy()
    for step in range(1, 30):
        action = np.full((2, 28), 0.3 * np.sin(step / 3.0))  # a swaying body, so that the wrist moves
        _, _, _, _, info = env.step(action)
        position = env.physics.body_pos[np.arange(2), wrist]
        lin, _ = env.physics.body_velocities(slice(None))
        speed = np.linalg.norm(lin[np.arange(2), wrist], axis=-1)
        # the pointing wrist's own velocity: its displacement over the step, within the step's change of speed
        assert np.all(np.abs(np.linalg.norm(position - previous, axis=-1) * 30.0 - speed) < 0.5 * speed + 0.02)
        previous = position.copy()
        expected = (np.exp(-0.5 * (info["pointing_angle"] / math.radians(5.0)) ** 2)
                    * np.exp(-0.5 * (speed / 0.05) ** 2))
        np.testing.assert_allclose(info["reward_hold"], expected, rtol=1e-6, atol=1e-300)
        after = step / 30.0 >= np.array([0.4, 1.2]) - 1e-9
        np.testing.assert_allclose(info["reward_share_hold"], np.where(after, 0.7 * expected, 0.0), rtol=1e-6,
                                   atol=1e-300)


def test_the_rays_rate_of_turn_is_the_angle_it_turned_over_the_step():
    from deixis.sim.rewards import ray_direction, ray_turn_rate

    east = ray_direction(np.zeros((1, 3)), np.array([[2.0, 0.0, 0.0]]))
    turned = np.array([[math.cos(0.01), math.sin(0.01), 0.0]])
    assert ray_turn_rate(east, turned, 1 / 30)[0] == pytest.approx(0.3)  # 0.01 rad in a 30 Hz step
    assert ray_turn_rate(east, east, 1 / 30)[0] == 0.0
    assert ray_turn_rate(east, -east, 0.5)[0] == pytest.approx(2 * math.pi)  # half a turn in half a second
    # the direction, not the points: a ray carried sideways or stretched has not turned
    np.testing.assert_allclose(ray_direction(np.array([[0.3, -0.7, 0.2]]), np.array([[5.3, -0.7, 0.2]])), east)


@pytest.mark.parametrize("rule", ["eye_fingertip", "forearm"])
def test_a_ray_hold_reads_how_far_the_pointing_ray_turned(clips, rule):
    """With hold_stillness "ray", the hold's stillness is the angle the pointing ray (the rule's own two points)
    turned over the step, per second; a reset starts it afresh."""
    sd_deg, rate_sd_deg = 80.0, 400.0  # wide kernels, so that the rate can be read back from the reward
    env = PointingVecEnv(2, clips, SimConfig().with_updates(
        **{**TEMPO, "pointing_rule": rule}, w_hold=0.7, hold_sd_deg=sd_deg, hold_stillness="ray",
        hold_ray_rate_sd_deg=rate_sd_deg), autoreset=False)
    env.reset(seed=0, options={"init": "rest", "target": TARGET, "duration": 2.0, "rise": [0.4, 1.2]})
    points = ((env._elbow, env._wrist) if rule == "forearm" else None)

    def direction():
        rows = np.arange(2)
        if points:
            origin, tip = (env.physics.body_pos[rows, b[env.hand]] for b in points)
        else:
            origin, tip = env.physics.site_pos[rows, env._eye], env.physics.site_pos[rows, env._fingertip[env.hand]]
        return (tip - origin) / np.linalg.norm(tip - origin, axis=-1, keepdims=True)

    turned = []
    before = direction()
    for step in range(1, 30):
        _, _, _, _, info = env.step(np.full((2, 28), 0.3 * np.sin(step / 3.0)))  # a swaying body
        after = direction()
        rate = np.arccos(np.clip(np.sum(before * after, axis=-1), -1.0, 1.0)) * 30.0
        on_target = np.exp(-0.5 * (info["pointing_angle"] / math.radians(sd_deg)) ** 2)
        expected = on_target * np.exp(-0.5 * (rate / math.radians(rate_sd_deg)) ** 2)
        np.testing.assert_allclose(info["reward_hold"], expected, rtol=1e-6)
        after_rise = step / 30.0 >= np.array([0.4, 1.2]) - 1e-9
        np.testing.assert_allclose(info["reward_share_hold"], np.where(after_rise, 0.7 * expected, 0.0), rtol=1e-6)
        turned.append(rate)
        before = after
    assert np.max(turned) > 1.0  # the ray did turn, by over a degree a step
    env.reset(seed=1, options={"init": "rest", "target": TARGET, "duration": 2.0, "rise": [0.4, 1.2]})
    _, _, _, _, info = env.step(np.zeros((2, 28)))
    assert np.all(info["reward_hold"] > 0.99 * np.exp(-0.5 * (info["pointing_angle"] / math.radians(sd_deg)) ** 2))


def test_the_hold_kernel_needs_both_on_target_and_still():
    from deixis.sim.rewards import hold_reward

    on, off = math.radians(0.0), math.radians(5.0)
    assert hold_reward(np.array(on), np.array(0.0), 5.0, 0.05) == 1.0
    assert hold_reward(np.array(off), np.array(0.0), 5.0, 0.05) == pytest.approx(math.exp(-0.5))
    assert hold_reward(np.array(on), np.array(0.05), 5.0, 0.05) == pytest.approx(math.exp(-0.5))
    assert hold_reward(np.array(off), np.array(0.10), 5.0, 0.05) == pytest.approx(math.exp(-0.5 - 2.0))


def test_the_check_reads_a_landing_on_time_and_a_hold_that_does_not_drift():
    from deixis.evaluation.training_check import hold_angles

    t = np.arange(61) / 30.0
    on_time = np.where(t < 0.75, 40.0 * (1 - t / 0.75), 1.0)  # on target at the asked rise, then still
    late = np.maximum(40.0 * (1 - t / 1.5), 1.0)  # 20 degrees off at the rise, creeps in after it
    drifting = np.where(t < 0.75, 40.0 * (1 - t / 0.75), 1.0 + 8.0 * (t - 0.75))  # lands, then wanders off
    at_rise = 22  # 0.75 s at 30 Hz, rounded
    check = hold_angles(np.stack([on_time] * 3), at_rise, np.zeros(3, bool))
    assert check == {"heldout_angle_at_rise_deg": pytest.approx(1.0, abs=1.2), "heldout_hold_angle_deg": 1.0}
    late_check = hold_angles(np.stack([late] * 3), at_rise, np.zeros(3, bool))
    assert late_check["heldout_hold_angle_deg"] == pytest.approx(40.0 * (1 - at_rise / 30.0 / 1.5), abs=1e-3)
    drift = hold_angles(np.stack([drifting] * 3), at_rise, np.zeros(3, bool))
    assert drift["heldout_angle_at_rise_deg"] < 2.0 and drift["heldout_hold_angle_deg"] == pytest.approx(11.0)
    # a fall ends the hold: it counts as 180, and NaN after it does not hide it
    fallen = np.stack([on_time, on_time, on_time])
    fallen[1:, 40:] = np.nan
    assert hold_angles(fallen, at_rise, np.array([False, True, True]))["heldout_hold_angle_deg"] == 180.0
