"""Context in the pointing environment: distractor scenes per episode in the observation, the legibility reward,
their config keys; and that with the defaults (no context) nothing changed."""

import math
import re

import numpy as np
import pytest

from deixis import transforms as tf
from deixis.body import HANDS, Pose, humanoid
from deixis.context import angles_at
from deixis.errors import DeixisError
from deixis.observer import observe
from deixis.sim import PointingVecEnv, SimConfig
from deixis.sim import rewards as rw
from deixis.sim.demo_clips import pointing_clip
from deixis.sim.observations import STATE_DIM

H = humanoid()


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2, abduction=0.5)]


def heading_of(qpos):
    return np.array([tf.quat_to_mat(tf.heading_quat_inv(q)) for q in qpos[:, 3:7]])


# ----- defaults: exactly as before -------------------------------------------------------------------------
# A default env's rollout (seed 11, actions from default_rng(5)), recorded before the context options landed.
BEFORE = {
    "deepmimic": (229, 3452.9629054281763, [0.888902, -0.009347, 0.090282, 0.281383, 1.978678, 0.580546, 0.597948],
                  [0.4076101, 0.1333547, 0.1810165]),
    "amp": (228, 3445.8980905551366, [0.888902, -0.009347, 0.090282, 0.281383, 1.978678, 0.580546, 0.597948],
            [0.0883552, 0.060425, 0.0970966]),
    "task": (228, 3216.999396733446, [0.888902, -0.009347, 0.090282, 0.281383, 1.608556, 1.071904, 0.089647],
             [0.2745157, 0.1844551, 0.2417315]),
}
INFO_KEYS = ["_final_obs", "body_pos", "episode_length", "episode_return", "fell", "final_obs", "hand",
             "has_reference", "phase", "physics_failure", "physics_failures", "pointing_angle", "reward_com",
             "reward_end_effector", "reward_imitation", "reward_pointing", "reward_pose", "reward_velocity",
             "target", "target_present", "time"]
# Each paid term's weighted share of the reward (deixis.sim.reward_terms): amp's tracking weight is 0 by default.
SHARES = {"deepmimic": ["reward_share_tracking", "reward_share_task"], "amp": ["reward_share_task", "amp_obs"],
          "task": ["reward_share_task"]}


@pytest.mark.parametrize("mode", sorted(BEFORE))
def test_default_env_observations_rewards_and_layout_are_as_before(clips, mode):
    dim, obs_sum, obs_last, reward_last = BEFORE[mode]
    env = PointingVecEnv(3, clips, SimConfig().with_updates(mode=mode, rsi_probability=0.5, target_jitter=0.2))
    rng = np.random.default_rng(5)
    obs, info = env.reset(seed=11)
    rows = [obs]
    for _ in range(6):
        obs, reward, _, _, info = env.step(rng.uniform(-0.3, 0.3, size=(3, 28)))
        rows.append(obs)
    assert obs.shape == (3, dim) and env.single_observation_space.shape == (dim,)
    assert "context" not in env.layout and list(env.layout)[-2:] == ["target", "hand"]
    assert env.layout["hand"].stop == dim
    assert sorted(info) == sorted(INFO_KEYS + SHARES[mode])
    assert "reward_legibility" not in info and "context_objects" not in info
    np.testing.assert_allclose(obs[0, [0, 5, 50, 150, -5, -4, -3]], obs_last, atol=2e-5)
    np.testing.assert_allclose(reward, reward_last, atol=2e-5)
    assert np.sum(np.abs(np.array(rows), dtype=np.float64)) == pytest.approx(obs_sum, rel=1e-5)


# ----- observation ------------------------------------------------------------------------------------------
def test_context_slots_hold_the_scene_in_the_heading_frame_with_mask(clips):
    base = PointingVecEnv(5, clips, SimConfig().with_updates(rsi_probability=0.5))
    env = PointingVecEnv(5, clips, SimConfig().with_updates(rsi_probability=0.5, context_objects=4))
    obs0, info0 = base.reset(seed=4)
    obs, info = env.reset(seed=4)
    assert obs.shape[1] == obs0.shape[1] + 16 == env.single_observation_space.shape[0]
    assert env.layout["context"] == slice(obs0.shape[1], obs0.shape[1] + 16)
    assert {k: v for k, v in env.layout.items() if k != "context"} == base.layout
    np.testing.assert_array_equal(obs[:, :obs0.shape[1]], obs0)  # same goals and state per seed
    assert info["context_objects"].shape == (5, 4, 3) and info["context_mask"].all()
    slots = obs[:, env.layout["context"]].reshape(5, 4, 4)
    heading, root = heading_of(env.physics.qpos), env.physics.qpos[:, :3]
    expected = np.einsum("nij,nkj->nki", heading, info["context_objects"] - root[:, None])
    np.testing.assert_allclose(slots[..., :3], expected, atol=1e-5)
    assert np.all(slots[..., 3] == 1.0)
    # Each scene's distractors sit at its episode's separation from the target, seen from the eye at reset.
    eye = env.physics.site_pos[:, H.site("eye")]
    assert set(info["context_separation"]) <= {5.0, 10.0, 20.0, 40.0}
    for e in range(5):
        np.testing.assert_allclose(np.degrees(angles_at(eye[e], env.target[e], env.context[e])),
                                   info["context_separation"][e], atol=1e-6)
    # Stepping keeps the scene and recomputes the slots in the new heading frame.
    obs, _, _, _, info = env.step(np.zeros((5, 28)))
    np.testing.assert_array_equal(info["context_objects"], env.context)
    heading, root = heading_of(env.physics.qpos), env.physics.qpos[:, :3]
    expected = np.einsum("nij,nkj->nki", heading, env.context - root[:, None])
    np.testing.assert_allclose(obs[:, env.layout["context"]].reshape(5, 4, 4)[..., :3], expected, atol=1e-5)


def test_context_is_deterministic_per_seed_and_follows_the_configured_separations(clips):
    cfg = SimConfig().with_updates(mode="amp", context_objects=4, context_separation_deg=[10], w_legibility=0.5)

    def run(seed):
        env = PointingVecEnv(4, clips, cfg)
        rng = np.random.default_rng(0)
        out = [env.reset(seed=seed)[0]]
        for _ in range(8):
            obs, reward, *_ , info = env.step(rng.uniform(-0.3, 0.3, size=(4, 28)))
            out += [obs, reward, info["reward_legibility"], info["context_objects"]]
        return out, env

    a, env = run(3)
    b, _ = run(3)
    c, _ = run(4)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0][:, env.layout["context"]], c[0][:, env.layout["context"]])
    assert np.all(env.context_separation == 10.0)


def test_clutter_scenes_and_given_objects(clips):
    cfg = SimConfig().with_updates(mode="task", target_source="region", context_objects=3, context_mode="clutter",
                    context_clutter_half_size=0.3)
    env = PointingVecEnv(6, clips, cfg)
    _, info = env.reset(seed=1)
    offset = info["context_objects"] - info["target"][:, None]
    assert np.all(np.abs(offset) <= 0.3) and info["context_mask"].all()
    assert np.all(np.isnan(info["context_separation"]))
    # Given objects are used exactly; slots past them stay empty (zeros, mask 0).
    given = np.array([[1.5, 0.4, 1.2], [1.6, -0.4, 1.0]])
    obs, info = env.reset(seed=1, options={"context": given})
    np.testing.assert_array_equal(info["context_objects"][:, :2], np.broadcast_to(given, (6, 2, 3)))
    assert info["context_mask"].tolist() == [[True, True, False]] * 6
    slots = obs[:, env.layout["context"]].reshape(6, 3, 4)
    assert np.all(slots[:, 2] == 0.0) and np.all(slots[:, :2, 3] == 1.0)
    with pytest.raises(DeixisError, match="k <= 3"):
        env.reset(options={"context": np.zeros((4, 3))})
    with pytest.raises(DeixisError, match="context_objects is 0"):
        PointingVecEnv(1, clips).reset(options={"context": given})


def test_set_goal_redraws_the_scene_around_the_new_target(clips):
    env = PointingVecEnv(2, clips, SimConfig().with_updates(context_objects=4, context_separation_deg=(20,)))
    env.reset(seed=0)
    before = env.context.copy()
    target = np.array([1.8, -0.7, 1.4])
    obs = env.set_goal(target, ids=[1])
    np.testing.assert_array_equal(env.context[0], before[0])
    assert not np.allclose(env.context[1], before[1])
    eye = env.physics.site_pos[1, H.site("eye")]
    np.testing.assert_allclose(np.degrees(angles_at(eye, target, env.context[1])), 20.0, atol=1e-6)
    heading, root = heading_of(env.physics.qpos[[1]])[0], env.physics.qpos[1, :3]
    np.testing.assert_allclose(obs[1, env.layout["context"]].reshape(4, 4)[:, :3],
                               (env.context[1] - root) @ heading.T, atol=1e-5)


# ----- legibility reward ------------------------------------------------------------------------------------
EYE = np.array([0.09, 0.0, 1.5])


def pose_pointing_at(point, hand="right", eye=EYE):
    """A pose whose eye -> fingertip line runs exactly through ``point`` (the fingertip 0.7 m from the eye),
    and whose shoulder sits on that line behind the fingertip, so that arm and eye lines agree."""
    d = (point - eye) / np.linalg.norm(point - eye)
    body = np.zeros((len(H.body_names), 3))
    sites = np.zeros((len(H.site_names), 3))
    sites[H.site("eye")] = eye
    sites[H.site(f"{hand}_fingertip")] = eye + 0.7 * d
    body[H.body(f"{hand}_shoulder")] = eye + 0.1 * d
    return body, sites


def stack_poses(pairs):
    body = np.stack([b for b, _ in pairs])
    sites = np.stack([s for _, s in pairs])
    n = len(pairs)
    return Pose(body, np.broadcast_to(np.eye(3), (n, len(H.body_names), 3, 3)), sites, None)


def test_legibility_is_high_pointing_at_the_target_and_low_pointing_at_a_distractor():
    target = np.array([2.0, -0.5, 1.3])
    # four distractors 20 degrees from the target, seen from the eye
    from deixis.context import make_scene
    scene = make_scene(target, 20.0, k=4, seed=2, eye=EYE)
    distractors = scene.distractors
    for view in ("behind", "facing", "beside"):
        pose = stack_poses([pose_pointing_at(target), pose_pointing_at(distractors[1])])
        leg = rw.legibility_reward(pose, np.array([0, 0]), np.stack([target, target]),
                                   np.stack([distractors, distractors]), view=view)
        assert leg[0] > 0.95 and leg[1] < 0.01, view
    # Masked-out distractors do not count: with none left the target is the only reading.
    pose = stack_poses([pose_pointing_at(distractors[1])])
    assert rw.legibility_reward(pose, np.array([0]), target[None], distractors[None],
                                np.zeros((1, 4), bool))[0] == 1.0


def test_legibility_matches_the_bayes_observer_with_mixed_hands():
    rng = np.random.default_rng(0)
    target = rng.uniform([1, -1, 0.8], [2.5, 1, 1.8], size=(6, 3))
    distractors = target[:, None] + rng.normal(0, 0.3, size=(6, 3, 3))
    hands = np.array([0, 1, 1, 0, 1, 0])
    points = target + rng.normal(0, 0.1, size=(6, 3))
    pose = stack_poses([pose_pointing_at(p, HANDS[h]) for p, h in zip(points, hands)])
    leg = rw.legibility_reward(pose, hands, target, distractors, view="facing")
    for e in range(6):
        one = Pose(pose.body_pos[e:e + 1], pose.body_rot[e:e + 1], pose.site_pos[e:e + 1], None)
        objects = np.concatenate([target[e:e + 1], distractors[e]])
        want = observe(one, HANDS[hands[e]], objects, "bayes", "facing")[0, 0]
        assert leg[e] == pytest.approx(want, abs=1e-12)


def test_env_reports_legibility_in_unit_interval_and_adds_it_to_the_reward(clips):
    def rollout(w):
        env = PointingVecEnv(4, clips, SimConfig().with_updates(mode="deepmimic", context_objects=4, w_legibility=w,
                                                 context_separation_deg=(40,), context_viewpoint="beside"))
        env.reset(seed=2, options={"clip": [0, 1, 0, 1], "init": "start"})
        out = []
        for _ in range(40):  # PD-track the references into their apex
            _, reward, _, _, info = env.step(env.reference_tracking_action())
            out.append((reward, info))
        return out

    for (r0, i0), (r1, i1) in zip(rollout(0.0), rollout(0.7)):
        leg = i1["reward_legibility"]
        assert leg.shape == (4,) and np.all((leg >= 0) & (leg <= 1))
        np.testing.assert_array_equal(i0["reward_legibility"], leg)  # logged at weight 0 too
        np.testing.assert_allclose(r1, r0 + np.float32(0.7) * leg, atol=1e-6)


# ----- config ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("changes, message", [
    ({"context_objects": 17}, "sim.context.context_objects must be a whole number in [0, 16], got 17"),
    ({"context_objects": -1}, "sim.context.context_objects must be a whole number in [0, 16]"),
    ({"context_objects": 2.5}, "sim.context.context_objects must be a whole number"),
    ({"context_mode": "dense"}, "sim.context.context_mode must be one of separation, clutter, got 'dense'"),
    ({"context_viewpoint": "above"}, "sim.context.context_viewpoint must be one of facing, beside, behind"),
    ({"context_separation_deg": []}, "sim.context.context_separation_deg must be a non-empty list"),
    ({"context_separation_deg": [5, 0]}, "sim.context.context_separation_deg must be a non-empty list"),
    ({"context_separation_deg": [200]}, "sim.context.context_separation_deg must be"),
    ({"context_separation_deg": "5"}, "sim.context.context_separation_deg must be"),
    ({"context_separation_deg": [float("nan")]}, "sim.context.context_separation_deg must be"),
    ({"context_clutter_half_size": 0}, "sim.context.context_clutter_half_size must be a finite number > 0"),
    ({"w_legibility": -0.1}, "sim.reward.w_legibility must be a finite number >= 0"),
    ({"w_legibility": math.inf, "context_objects": 4}, "sim.reward.w_legibility must be a finite number >= 0"),
    ({"w_legibility": 0.5}, "sim.reward.w_legibility = 0.5 needs sim.context.context_objects > 0"),
])
def test_bad_context_values_are_refused_in_one_line(changes, message):
    with pytest.raises(DeixisError, match=re.escape(message)) as err:
        SimConfig().with_updates(**changes)
    assert "\n" not in str(err.value)


def test_context_config_round_trips_and_observation_dim_counts_slots():
    cfg = SimConfig().with_updates(**{"context_objects": 16, "context_separation_deg": [5, 12.5], "w_legibility": 1})
    assert cfg.context.context_separation_deg == (5.0, 12.5)
    assert SimConfig.from_dict(cfg.to_dict()) == cfg
    env = PointingVecEnv(1, None, cfg.with_updates(mode="task"))
    assert env.single_observation_space.shape == (STATE_DIM + 5 + 64,)
