"""The mirrored hand (design D57): an observation's mirror image is the observation of the mirror-image state
(checked against the env's own observation of a reflected MuJoCo state, every block), a mirrored policy's
movement is the mirror image of its other hand's, and the file, the CLI and the ONNX bundle carry it."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

from deixis.body import HANDS, humanoid
from deixis.errors import DeixisError
from deixis.evaluation.protocol import control_steps, rollout_from_rest
from deixis.rl.networks import Actor
from deixis.rl.normalizer import RunningNormalizer
from deixis.rl.policy import Policy, load_policy, write_mirrored_policy
from deixis.sim.env import PointingVecEnv
from deixis.sim.observations import mirror_map

FLIP_Y = np.array([1.0, -1.0, 1.0])


def mirrored_state(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The reflection through the world's xz-plane of a MuJoCo state (qpos 35, qvel 34), written out by hand:
    positions and linear velocity flip y, the root's quaternion flips its x and z parts, its angular velocity
    (an axial vector, in the body frame) flips x and z, and the joints trade sides through their axes."""
    h = humanoid()
    root_pos, root_quat = h.mirror_root(qpos[:3], qpos[3:7])
    q = np.concatenate([root_pos, root_quat, h.mirror_joints(qpos[7:])])
    v = np.concatenate([qvel[:3] * FLIP_Y, qvel[3:6] * -FLIP_Y, h.mirror_joints(qvel[6:])])
    return q, v


def every_block_env() -> PointingVecEnv:
    """Two envs whose observation has every block a task policy can have (context, aim, withdrawal, tempo)."""
    config = {"mode": "task", "context": {"context_objects": 3},
              "observation": {"observe_aim": True, "observe_withdrawal": True, "observe_tempo": True}}
    return PointingVecEnv(num_envs=2, config=config)


def test_the_mirror_of_an_observation_is_the_observation_of_the_mirrored_state():
    env = every_block_env()
    env.reset(seed=3)
    h, rng = humanoid(), np.random.default_rng(7)
    lo, hi = h.joint_ranges.T
    joints = rng.uniform(lo, hi) * 0.5
    yaw, tilt = 0.7, 0.15  # a turned, slightly tipped root, so that the heading frame is not the world's
    quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    tip = np.array([np.cos(tilt / 2), np.sin(tilt / 2), 0.0, 0.0])
    w1, x1, y1, z1 = quat
    w2, x2, y2, z2 = tip
    quat = np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])
    qpos = np.concatenate([[0.2, -0.3, 0.9], quat, joints])
    qvel = rng.normal(size=34)
    mq, mv = mirrored_state(qpos, qvel)
    env.physics.set_state(np.arange(2), np.stack([qpos, mq]), np.stack([qvel, mv]), np.stack([joints, mq[7:]]))
    target = np.array([1.5, 0.8, 1.9])
    env.target[:] = [target, target * FLIP_Y]
    env.hand[:] = [HANDS.index("left"), HANDS.index("right")]
    context = rng.normal(size=(3, 3)) + [2.0, 0.0, 1.0]
    env.context[:] = [context, context * FLIP_Y]
    env.context_mask[:] = [[True, True, False]] * 2
    env.rise[:] = 0.9
    env.movement_start[:] = -0.3
    env.withdraw_at[:] = [0.0, 0.0]  # both withdrawn, so the cue reads 1 in both
    obs = env._observe(env._kinematics()).astype(np.float64)
    perm, sign = mirror_map(env.layout)
    for name, block in env.layout.items():
        np.testing.assert_allclose((obs[0][perm] * sign)[block], obs[1][block], atol=2e-5, err_msg=name)
    assert np.abs(obs[0] - obs[1]).max() > 0.1  # the state is not its own mirror image


def test_the_mirror_map_undoes_itself_and_knows_every_block():
    env = every_block_env()
    perm, sign = mirror_map(env.layout)
    x = np.random.default_rng(0).normal(size=len(perm))
    twice = (x[perm] * sign)[perm] * sign
    np.testing.assert_array_equal(twice, x)
    assert sorted(perm) == list(range(len(perm)))
    with pytest.raises(ValueError, match="no mirror image"):
        mirror_map({**env.layout, "something_new": slice(len(perm), len(perm) + 1)})


def random_policy(seed: int = 0) -> Policy:
    """A task policy with random weights (its last layer too), so that its two hands act differently."""
    env = PointingVecEnv(num_envs=1, config={"mode": "task"})
    size = env.single_observation_space.shape[0]
    torch.manual_seed(seed)
    actor = Actor(size, 28, [32, 32])
    torch.nn.init.normal_(actor.mean_net[-1].weight, std=0.05)
    norm = RunningNormalizer(size)
    meta = {"experiment": "random", "sim_config": env.config.to_dict(),
            "obs_layout": {k: [s.start, s.stop] for k, s in env.layout.items()}}
    return Policy(actor, norm, meta)


def test_a_mirrored_hand_acts_as_the_mirror_image_of_the_other():
    policy = random_policy()
    mirrored = policy.mirrored("left")
    perm, sign = mirror_map(policy.obs_layout)
    obs = np.random.default_rng(1).normal(size=(4, policy.obs_size))
    hand = policy.obs_layout["hand"]
    obs[:, hand] = [[1, 0], [0, 1], [1, 0], [0, 1]]  # right, left, right, left
    plain, mirror = policy.act(obs), mirrored.act(obs)
    right = obs[:, hand.start] > 0.5
    np.testing.assert_array_equal(mirror[right], plain[right])  # the kept hand is untouched
    expected = humanoid().mirror_joints(policy.act(obs[~right][:, perm] * sign))
    np.testing.assert_allclose(mirror[~right], expected, atol=1e-6)
    assert np.abs(mirror[~right] - plain[~right]).max() > 1e-3  # and the mirrored one changed
    assert mirrored.mirrored(None).mirrored_hand is None and policy.mirrored_hand is None


def test_a_mirrored_policy_moves_as_the_mirror_image_of_its_other_hand():
    """Physics too: the left hand's movement toward a target is the right hand's toward the mirrored target."""
    policy = load_policy("anywhere").mirrored("left")
    target = np.array([1.2, -0.9, 1.6])
    steps = control_steps(1.5)
    roll = rollout_from_rest(policy, np.stack([target, target * FLIP_Y]), ["right", "left"], np.full(2, 1.5),
                             np.full(2, steps))
    h = humanoid()
    right = roll.body_pos[0, :, h.body("right_wrist")]
    left = roll.body_pos[1, :, h.body("left_wrist")]
    np.testing.assert_allclose(left * FLIP_Y, right, atol=2e-3)
    assert np.linalg.norm(right[-1] - right[0]) > 0.2  # it did move
    np.testing.assert_allclose(roll.angles[1], roll.angles[0], atol=0.5)


def test_the_mirrored_hand_is_kept_in_the_file_and_refused_where_it_cannot_be(tmp_path):
    out = tmp_path / "m.pt"
    copy = write_mirrored_policy("anywhere", "left", out)
    assert copy.mirrored_hand == "left" and load_policy(out).mirrored_hand == "left"
    base = load_policy("anywhere")
    for a, b in zip(copy.actor.state_dict().values(), base.actor.state_dict().values()):
        assert torch.equal(a, b)
    back = write_mirrored_policy(out, None, tmp_path / "plain.pt")
    assert back.mirrored_hand is None
    with pytest.raises(DeixisError, match="must be one of"):
        base.mirrored("up")
    blind = random_policy()
    blind.meta["obs_layout"] = {k: v for k, v in blind.meta["obs_layout"].items() if k != "hand"}
    with pytest.raises(DeixisError, match="does not observe its pointing hand"):
        blind.mirrored("left")


def test_the_mirror_command_writes_a_copy_and_info_names_its_hand(tmp_path):
    out = tmp_path / "m.pt"
    cmd = [sys.executable, "-m", "deixis.cli", "mirror", "anywhere", "--hand", "left", "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "left hand runs as the mirror image of its right hand" in done.stdout
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode != 0 and "exists" in again.stderr and "Traceback" not in again.stderr
    info = subprocess.run([sys.executable, "-m", "deixis.cli", "info", str(out)], capture_output=True, text=True)
    assert info.returncode == 0, info.stderr
    assert "mirrored hand: left" in info.stdout


def test_the_onnx_bundle_of_a_mirrored_policy_mirrors_too(tmp_path):
    ort = pytest.importorskip("onnxruntime", reason="pip install 'deixis[export]' (make test installs it)")
    from deixis.outputs.export import export_onnx

    policy = write_mirrored_policy("anywhere", "left", tmp_path / "m.pt")
    model, sidecar = export_onnx(policy, tmp_path / "m.onnx")
    rng = np.random.default_rng(2)
    mean, std = policy.normalizer.mean, np.sqrt(policy.normalizer.var)
    obs = (mean + rng.normal(size=(40, policy.obs_size)) * std).astype(np.float32)
    hand = policy.obs_layout["hand"]
    obs[:, hand] = np.eye(2)[np.arange(40) % 2]  # right and left rows in turn
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    actions = session.run(None, {"obs": obs})[0]
    np.testing.assert_allclose(actions, policy.act(obs), atol=1e-5)
    plain = load_policy("anywhere").act(obs)
    assert np.abs(actions[1::2] - plain[1::2]).max() > 1e-2  # the left rows are not the plain policy's
    np.testing.assert_allclose(actions[::2], plain[::2], atol=1e-5)
    import json

    assert json.loads(sidecar.read_text())["policy"]["mirrored_hand"] == "left"
    state = ort.InferenceSession(str(model.with_suffix(".state.onnx")), providers=["CPUExecutionProvider"])
    h = humanoid()
    qpos = np.tile(h.qpos(*h.standing_root(), h.rest_pose()), (2, 1))
    feeds = {"qpos": qpos, "qvel": np.zeros((2, 34)), "target": np.array([[1.0, 0.8, 1.6], [1.0, 0.8, 1.6]]),
             "hand": np.array([[1.0, 0.0], [0.0, 1.0]])}
    action, built = state.run(None, feeds)
    np.testing.assert_allclose(action, policy.act(built), atol=1e-5)


class RecordingEnv(PointingVecEnv):
    """A pointing env that keeps the actions it was stepped with."""

    def step(self, actions):
        self.received.append(np.array(actions))
        return super().step(actions)


def test_a_mirrored_rollout_stores_one_hand_and_steps_the_env_with_reflected_actions():
    from deixis.rl.policy import HandMirror
    from deixis.rl.ppo import PPO, PPOConfig, collect_rollout

    env = RecordingEnv(num_envs=6, config={"mode": "task", "goal": {"hand": "random"}})
    env.received = []
    obs, _ = env.reset(seed=4)
    hand = env.layout["hand"]
    assert obs[:, hand.start].min() == 0 and obs[:, hand.start].max() == 1  # both hands in the batch
    torch.manual_seed(0)
    ppo = PPO(obs.shape[1], 28, PPOConfig(actor_hidden=[16], critic_hidden=[16]))
    torch.nn.init.normal_(ppo.actor.mean_net[-1].weight, std=0.05)
    left = obs[:, hand.start + HANDS.index("left")] > 0.5
    mirror = HandMirror(env.layout, "left")
    rollout, _ = collect_rollout(env, ppo, obs, 3, mirror=mirror)
    stored = rollout.raw_obs[0]
    np.testing.assert_allclose(stored, mirror.observations(obs, left), atol=1e-6)  # the left rows, reflected
    assert (stored[:, hand.start + HANDS.index("right")] == 1).all()  # every stored row is a right-hand one
    first = rollout.actions[0].numpy()
    np.testing.assert_allclose(env.received[0][left], humanoid().mirror_joints(first[left]), atol=1e-6)
    np.testing.assert_array_equal(env.received[0][~left], first[~left])


def test_a_mirrored_training_writes_a_mirrored_policy(tmp_path):
    from deixis.experiments import Experiment
    from deixis.training.trainer import Trainer

    d = {"name": "tiny-mirror", "data": {"source": "demo"}, "sim": {"mode": "task", "goal": {"hand": "random"}},
         "ppo": {"actor_hidden": [16], "critic_hidden": [16], "epochs": 1, "minibatch_size": 64},
         "train": {"num_envs": 4, "steps_per_iteration": 8, "total_samples": 64, "eval_episodes": 2,
                   "mirror_hand": "left"}}
    Trainer(Experiment.from_dict(d), tmp_path / "run", progress=False, tensorboard=False).train()
    assert load_policy(tmp_path / "run" / "policy.pt").mirrored_hand == "left"
    with pytest.raises(DeixisError, match="train.mirror_hand"):
        Experiment.from_dict({**d, "train": {**d["train"], "mirror_hand": "both"}})
