"""The batched pointing environment: imitation at the reference, termination, RSI, determinism, AMP, PD tracking."""

import gymnasium as gym
import numpy as np
import pytest

from deixis import transforms as tf
from deixis.body import humanoid
from deixis.errors import DeixisError
from deixis.sim import AMP_FEATURE_DIM, AMPReferenceSampler, PointingVecEnv, SimConfig
from deixis.sim.amp import clip_amp_features
from deixis.sim.demo_clips import pointing_clip


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2, abduction=0.5)]


def test_action_zero_is_rest_pose_and_map_inverts(clips):
    env = PointingVecEnv(2, clips)
    h = humanoid()
    assert np.allclose(env.actions.to_targets(np.zeros(28)), h.rest_pose())
    q = clips[0].joints[60]
    assert np.allclose(env.actions.to_targets(env.action_for_pose(q)), q)
    lo, hi = h.joint_ranges.T
    assert np.all(env.actions.to_targets(np.ones(28)) <= hi + 0.1 * (hi - lo) + 1e-12)


def test_imitation_reward_is_one_at_the_reference_state(clips):
    env = PointingVecEnv(6, clips, SimConfig().with_updates(rsi_probability=1.0))
    env.reset(seed=3)
    assert len(set(np.round(env.ref_time, 6))) > 1  # RSI spread the start phases
    terms = env.evaluate_rewards()
    for key in ("reward_pose", "reward_velocity", "reward_end_effector", "reward_com", "reward_imitation"):
        assert np.allclose(terms[key], 1.0, atol=1e-9), key


def test_rsi_starts_at_reference_frames_and_no_rsi_starts_at_frame_zero(clips):
    env = PointingVecEnv(8, clips, SimConfig().with_updates(rsi_probability=1.0))
    env.reset(seed=1)
    rows = env.reference.frames(env.clip_id, env.ref_time)
    assert np.allclose(env.physics.qpos, env.reference.qpos[rows])
    assert np.allclose(env.physics.qvel, env.reference.qvel[rows])
    assert np.all(env.episode_len == pytest.approx(env.reference.durations[env.clip_id] - env.ref_time))
    env = PointingVecEnv(4, clips, SimConfig().with_updates(rsi_probability=0.0))
    env.reset(seed=1)
    assert np.all(env.ref_time == 0.0)
    h = humanoid()
    assert np.allclose(env.physics.qpos[:, 7:], h.rest_pose())


def test_goal_from_clip_and_region_with_jitter(clips):
    env = PointingVecEnv(4, clips, SimConfig().with_updates(rsi_probability=0.0))
    _, info = env.reset(seed=0)
    for e in range(4):
        assert np.allclose(info["target"][e], env.reference.targets[env.clip_id[e]])
        assert info["hand"][e] == env.reference.hand[env.clip_id[e]]
    cfg = SimConfig().with_updates(target_source="region", target_region=((1, 2), (-1, 0), (1.0, 1.5)), target_jitter=0.2)
    env = PointingVecEnv(64, clips, cfg)
    _, info = env.reset(seed=0)
    t = info["target"]
    assert np.all(t >= np.array([0.9, -1.1, 0.9])) and np.all(t <= np.array([2.1, 0.1, 1.6]))
    obs = env.reset(seed=0)[0]
    goal = obs[:, env.layout["target"]]
    root = env.physics.qpos[:, :3]
    heading = np.array([tf.quat_to_mat(tf.heading_quat_inv(q)) for q in env.physics.qpos[:, 3:7]])
    assert np.allclose(goal, np.einsum("nij,nj->ni", heading, t - root), atol=1e-5)
    assert np.all(obs[:, env.layout["hand"]].sum(1) == 1)


def test_fall_terminates_and_resets(clips):
    env = PointingVecEnv(2, clips, SimConfig().with_updates(rsi_probability=0.0))
    env.reset(seed=0)
    h = humanoid()
    lying = h.qpos(np.array([0.0, 0.0, 0.12]), tf.quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), np.pi / 2),
                   h.rest_pose())
    env.physics.set_state(np.array([1]), lying[None], np.zeros((1, 34)), h.rest_pose()[None])
    obs, reward, terminated, truncated, info = env.step(np.zeros((2, 28)))
    assert terminated.tolist() == [False, True] and info["fell"].tolist() == [False, True]
    assert not truncated.any() and info["_final_obs"][1]
    assert info["final_obs"][1, 0] < 0.3  # root height of the fallen state
    assert obs[1, 0] > 0.8  # autoreset: standing again
    assert env.physics.qpos[1, 2] > 0.8


def test_physics_blowup_ends_the_episode_without_crashing(clips):
    env = PointingVecEnv(3, clips, SimConfig().with_updates(rsi_probability=0.0))
    env.reset(seed=0)
    qpos = env.physics.qpos[[2]].copy()
    qvel = np.full((1, 34), 1e8)
    env.physics.set_state(np.array([2]), qpos, qvel, qpos[:, 7:])
    obs, reward, terminated, truncated, info = env.step(np.zeros((3, 28)))
    assert info["physics_failure"].tolist() == [False, False, True] and terminated[2]
    assert info["physics_failures"] == 1 and reward[2] == 0.0
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(info["final_obs"]))
    assert all(np.all(np.isfinite(v)) for v in info.values() if isinstance(v, np.ndarray) and v.dtype.kind == "f")
    obs, *_ = env.step(np.zeros((3, 28)))
    assert np.all(np.isfinite(obs)) and env.physics.qpos[2, 2] > 0.8


def test_truncation_at_clip_end(clips):
    env = PointingVecEnv(1, clips[:1], SimConfig().with_updates(rsi_probability=0.0))
    env.reset(seed=0)
    steps = 0
    while True:
        steps += 1
        *_, terminated, truncated, info = env.step(np.zeros((1, 28)))
        if terminated[0] or truncated[0]:
            break
    assert truncated[0] and not terminated[0]
    assert steps == int(np.ceil(clips[0].duration / env.control_dt - 1e-9))
    assert info["phase"][0] == pytest.approx(1.0)


def _rollout(env, seed, steps=25):
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(rng.uniform(-0.3, 0.3, size=(env.num_envs, 28)))
        out += [obs, reward, term, trunc]
    return out


def test_same_seed_same_trajectory_at_any_thread_count(clips):
    cfg = SimConfig().with_updates(rsi_probability=0.5, target_jitter=0.2)
    a = _rollout(PointingVecEnv(4, clips, cfg), seed=7)
    b = _rollout(PointingVecEnv(4, clips, cfg), seed=7)
    c = _rollout(PointingVecEnv(4, clips, cfg.with_updates(nthread=2)), seed=7)
    d = _rollout(PointingVecEnv(4, clips, cfg), seed=8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert all(np.array_equal(x, y) for x, y in zip(a, c))
    assert not np.array_equal(a[0], d[0])


def test_amp_sampler_matches_env_features(clips):
    sampler = AMPReferenceSampler(clips, control_dt=1 / 30, amp_frames=2)
    samples = sampler.sample(50, np.random.default_rng(0))
    assert samples.shape == (50, 2 * AMP_FEATURE_DIM) and sampler.dim == 2 * AMP_FEATURE_DIM
    feats = np.concatenate([clip_amp_features(c) for c in clips])
    for half in (samples[:, :AMP_FEATURE_DIM], samples[:, AMP_FEATURE_DIM:]):
        # every sampled frame is a frame of a reference clip
        assert np.min(np.abs(half[:, None] - feats[None]).max(-1), axis=1).max() < 1e-12
    # consecutive frames are one control step (4 frames at 120 Hz) apart
    f0 = feats[: clips[0].n_frames]
    rows = [i for i in range(50) if np.abs(samples[i, :AMP_FEATURE_DIM] - f0).max(-1).min() < 1e-12]
    for i in rows:
        k = int(np.abs(samples[i, :AMP_FEATURE_DIM] - f0).max(-1).argmin())
        if k + 4 < len(f0) and np.ptp(f0[k:k + 5], axis=0).max() > 1e-9:
            assert np.allclose(samples[i, AMP_FEATURE_DIM:], f0[k + 4])
    env = PointingVecEnv(4, clips, SimConfig().with_updates(mode="amp", rsi_probability=1.0))
    obs, _ = env.reset(seed=2)
    assert obs.shape[1] == env.single_observation_space.shape[0] and "phase" not in env.layout
    rows = env.reference.frames(env.clip_id, env.ref_time)
    assert np.allclose(env.current_amp_features(), env.reference.amp[rows], atol=1e-9)
    _, _, _, _, info = env.step(np.zeros((4, 28)))
    assert info["amp_obs"].shape == (4, 2 * AMP_FEATURE_DIM)
    assert np.allclose(info["amp_obs"][:, :AMP_FEATURE_DIM], env.reference.amp[rows], atol=1e-9)


def test_evaluation_reset_from_rest_with_given_goal(clips):
    env = PointingVecEnv(2, clips)
    target = np.array([1.5, -0.5, 1.6])
    obs, info = env.reset(seed=0, options={"init": "rest", "target": target, "hand": "right", "duration": 0.5})
    assert not info["has_reference"].any() and np.allclose(info["target"], target)
    assert np.allclose(env.physics.qpos[:, 7:], humanoid().rest_pose())
    for k in range(15):
        obs, reward, term, trunc, info = env.step(np.zeros((2, 28)))
        assert np.allclose(info["reward_imitation"], 0.0)
        assert np.allclose(reward, 0.3 * info["reward_pointing"])
        if trunc.all():
            break
    assert k + 1 == 15 and info["body_pos"].shape == (2, 15, 3)


def test_config_and_option_errors(clips):
    with pytest.raises(DeixisError, match="unknown key"):
        SimConfig().with_updates(**{"substep": 4})
    with pytest.raises(DeixisError, match="no reference clips"):
        PointingVecEnv(2, None).reset(options={"clip": 0})
    env = PointingVecEnv(1, clips)
    with pytest.raises(DeixisError, match="unknown reset option"):
        env.reset(options={"start": 0})


def test_registered_single_env_runs():
    env = gym.make("deixis/Pointing-v0")
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape
    obs, reward, term, trunc, info = env.step(np.zeros(28, dtype=np.float32))
    assert np.isfinite(reward) and 0.0 <= reward <= 1.0 and not term
    env.close()


@pytest.mark.parametrize("imports", ["import deixis; assert 'gymnasium' not in sys.modules; import gymnasium",
                                     "import gymnasium; import deixis"])
@pytest.mark.slow
def test_the_documented_make_works_after_import_deixis(imports):
    """README: ``gymnasium.make("deixis/Pointing-v0", ...)`` after ``import deixis`` alone, in a fresh
    interpreter, in either import order; ``import deixis`` loads neither gymnasium nor the env."""
    import subprocess
    import sys

    code = (f"import sys; {imports}; assert 'deixis.sim.env' not in sys.modules; "
            "env = gymnasium.make('deixis/Pointing-v0', config={'nthread': 1}); obs, _ = env.reset(seed=0); "
            "print(type(env.unwrapped).__name__, obs.shape == env.observation_space.shape)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["PointingEnv", "True"]


def test_pd_tracking_the_reference_stays_up_with_high_imitation_reward(clips):
    """Plain PD tracking of the reference (no learning) completes the whole pointing clip upright."""
    env = PointingVecEnv(2, clips)
    env.reset(seed=0, options={"clip": [0, 1], "init": "start"})  # one env per clip, each from its frame 0
    imitation, angles = [], []
    for _ in range(1000):
        *_, terminated, truncated, info = env.step(env.reference_tracking_action())
        assert not terminated.any()
        imitation.append(info["reward_imitation"])
        angles.append(info["pointing_angle"])
        if truncated.all():
            break
    imitation = np.array(imitation)
    assert truncated.all() and imitation.mean() > 0.9 and imitation.min() > 0.7
    assert np.degrees(np.min(angles, axis=0)).max() < 10.0  # the apex points at the clip's target


def test_clipless_deepmimic_env_for_evaluation_with_per_env_goals():
    env = PointingVecEnv(2, None, SimConfig(mode="deepmimic"), autoreset=False)
    targets = np.array([[1.5, -0.5, 1.6], [1.2, 0.8, 1.0]])
    obs, info = env.reset(seed=0, options={"init": "rest", "target": targets,
                                           "hand": np.array(["right", "left"], dtype=object),
                                           "duration": np.array([0.2, 0.4])})
    assert obs.shape == (2, env.single_observation_space.shape[0]) and "phase" in env.layout
    assert info["hand"].tolist() == [0, 1] and np.allclose(info["target"], targets)
    truncated_at = [None, None]
    for k in range(12):
        obs, reward, term, trunc, info = env.step(np.zeros((2, 28)))
        for e in range(2):
            if trunc[e] and truncated_at[e] is None:
                truncated_at[e] = k + 1
    assert truncated_at == [6, 12]
    assert np.allclose(obs[:, env.layout["phase"]][:, 0], [1.0, 1.0])


def test_task_and_amp_mode_rewards(clips):
    env = PointingVecEnv(3, clips, SimConfig(mode="task"))
    obs, info = env.reset(seed=0)
    assert not info["has_reference"].any() and "phase" not in env.layout
    assert np.allclose(env.physics.qpos[:, 7:], humanoid().rest_pose())
    _, reward, _, _, info = env.step(np.zeros((3, 28)))
    assert np.allclose(reward, info["reward_pointing"]) and "amp_obs" not in info
    env = PointingVecEnv(3, clips, SimConfig().with_updates(mode="amp", w_task=0.5))
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros((3, 28)))
    assert np.allclose(reward, 0.5 * info["reward_pointing"]) and np.allclose(info["reward_imitation"], 0.0)


@pytest.mark.parametrize("mode", ["deepmimic", "amp"])
def test_the_reward_is_the_sum_of_its_named_terms_shares(clips, mode):
    """Every term of deixis.sim.reward_terms is paid and logged as its weight times its gated value; in amp mode
    the style term is listed (its weight and name) but left to the trainer."""
    from deixis.sim.reward_terms import reward_terms

    config = SimConfig().with_updates(mode=mode, w_task=0.4, w_precision=0.2, w_tracking=0.3, context_objects=2,
                       w_legibility=0.1, task_onset_s=0.1, rsi_probability=0.0, w_hold=0.15)
    names = [t.name for t in reward_terms(config)]
    assert names == ["tracking", "task", "precision", "legibility", "hold"] + (["style"] if mode == "amp" else [])
    env = PointingVecEnv(4, clips, config)
    env.reset(seed=2, options={"clip": [0, 1, 0, 1], "init": "start"})
    for step in range(6):
        _, reward, _, _, info = env.step(env.reference_tracking_action())
    paid = 1.0  # 0.2 s in: past the onset
    expected = {"tracking": 0.3 * info["reward_imitation"], "task": 0.4 * paid * info["reward_pointing"],
                "precision": 0.2 * paid * info["reward_precision"], "legibility": 0.1 * paid * info["reward_legibility"],
                "hold": 0.15 * paid * info["reward_hold"]}
    for name, share in expected.items():
        np.testing.assert_array_equal(info[f"reward_share_{name}"], share)
    assert "reward_share_style" not in info and info["reward_imitation"].min() > 0
    np.testing.assert_array_equal(reward, sum(expected.values()).astype(np.float32))
