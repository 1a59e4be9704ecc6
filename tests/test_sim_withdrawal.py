"""The target's withdrawal: the observation bit, the rest reward that replaces the task, when training episodes
withdraw their targets, and a whole gesture from `deixis generate --hold`."""

import numpy as np
import pytest

from deixis.body import humanoid
from deixis.errors import DeixisError
from deixis.sim import PointingVecEnv, SimConfig

WITHDRAWING = {"mode": "amp", "observe_withdrawal": True, "w_task": 0.5, "w_precision": 0.3,
               "pointing_rule": "eye_fingertip"}


def test_the_observation_says_whether_the_target_stands():
    env = PointingVecEnv(2, None, SimConfig().with_updates(**WITHDRAWING), autoreset=False)
    obs, _ = env.reset(seed=0, options={"init": "rest", "target": [2.0, -0.9, 1.45], "hand": "right",
                                        "withdraw": [0.5, np.inf]})
    bit = env.layout["target_withdrawn"]
    assert bit.stop == obs.shape[1] and obs[:, bit].ravel().tolist() == [0.0, 0.0]
    seen = []
    for _ in range(30):
        obs, _, _, _, info = env.step(np.zeros((2, 28)))
        seen.append(obs[:, bit].ravel())
    seen = np.array(seen)
    assert seen[:, 1].max() == 0.0 and (seen[:, 0] == 0).sum() == 14  # 0.5 s at 30 Hz: steps 1..14 still see it
    assert seen[14:, 0].min() == 1.0  # and from the withdrawal on the cue stays
    assert info["target_present"].tolist() == [False, True]
    obs = env.withdraw([1])
    assert obs[:, bit].ravel().tolist() == [1.0, 1.0]
    env.set_goal([1.0, 1.0, 1.2], ids=[1])  # a new target stands until it is withdrawn
    assert env.target_present().tolist() == [False, True]


def test_the_cue_reads_its_configured_value_once_withdrawn():
    env = PointingVecEnv(2, None, SimConfig().with_updates(**WITHDRAWING, withdrawn_cue=5.0), autoreset=False)
    obs, _ = env.reset(seed=0, options={"init": "rest", "target": [2.0, -0.9, 1.45], "hand": "right",
                                        "withdraw": [0.0, np.inf]})
    bit = env.layout["target_withdrawn"]
    assert obs[:, bit].ravel().tolist() == [5.0, 0.0]
    with pytest.raises(DeixisError, match="withdrawn_cue"):
        SimConfig().with_updates(withdrawn_cue=0.0)


def test_after_the_withdrawal_the_task_pays_for_rest_not_for_pointing():
    env = PointingVecEnv(2, None, SimConfig().with_updates(**WITHDRAWING), autoreset=False)
    env.reset(seed=0, options={"init": "rest", "target": [2.0, -0.9, 1.45], "hand": "right", "withdraw": [0.0, np.inf]})
    _, reward, _, _, info = env.step(np.zeros((2, 28)))  # zero action holds the rest pose
    gone, standing = reward
    assert info["reward_rest"][0] == pytest.approx(1.0, abs=1e-2)
    assert gone == pytest.approx((0.5 + 0.3) * info["reward_rest"][0], rel=1e-6)
    assert standing == pytest.approx(0.5 * info["reward_pointing"][1] + 0.3 * info["reward_precision"][1], rel=1e-6)
    # the rest reward falls with the wrist's distance from rest
    from deixis.sim import rewards as rw

    assert rw.rest_reward(np.array([[0.1, 0, 0]]), np.zeros((1, 3)), 40.0)[0] == pytest.approx(np.exp(-0.4))


def test_a_fine_rest_kernel_is_averaged_with_the_wide_one():
    """rest_fine_scale: the rest term is the mean of the two kernels, from an arm still raised."""
    def rest_after_a_raise(**reward):
        env = PointingVecEnv(1, None, SimConfig().with_updates(**WITHDRAWING, **reward), autoreset=False)
        env.reset(seed=0, options={"init": "rest", "target": [2.0, -0.9, 1.45], "hand": "right", "withdraw": [0.0]})
        lift = np.zeros((1, 28))
        lift[0, humanoid().joint("right_shoulder_y")] = -1.0  # the arm up and forward, away from rest
        for _ in range(10):
            _, _, _, _, info = env.step(lift)
        return info["reward_rest"][0]

    wide, narrow = rest_after_a_raise(rest_scale=3.0), rest_after_a_raise(rest_scale=40.0)
    both = rest_after_a_raise(rest_scale=3.0, rest_fine_scale=40.0)
    assert narrow < 0.9 * wide and both == pytest.approx((wide + narrow) / 2, rel=1e-9)


def test_the_rest_term_has_a_weight_of_its_own_when_one_is_given():
    """sim.reward.w_rest replaces the default w_task + w_precision; pointing's pay is unchanged."""
    config = SimConfig().with_updates(**WITHDRAWING, w_rest=0.2)
    assert config.rest_weight == 0.2 and SimConfig().with_updates(**WITHDRAWING).rest_weight == pytest.approx(0.8)
    env = PointingVecEnv(2, None, config, autoreset=False)
    env.reset(seed=0, options={"init": "rest", "target": [2.0, -0.9, 1.45], "hand": "right", "withdraw": [0.0, np.inf]})
    _, reward, _, _, info = env.step(np.zeros((2, 28)))
    assert reward[0] == pytest.approx(0.2 * info["reward_rest"][0], rel=1e-6)
    assert info["reward_share_rest"][0] == pytest.approx(reward[0], rel=1e-6)
    assert reward[1] == pytest.approx(0.5 * info["reward_pointing"][1] + 0.3 * info["reward_precision"][1], rel=1e-6)
    with pytest.raises(DeixisError, match="w_rest"):
        SimConfig().with_updates(w_rest=-0.1)


def test_training_episodes_withdraw_a_clips_own_target_when_its_person_retracted():
    from deixis.default_data import open_dataset

    clips = open_dataset("synthetic:sphere", progress=False).selection_clips("whole")[:4]
    cfg = {**WITHDRAWING, "withdraw_fraction": 1.0, "target_source": "space", "clip_target_fraction": 1.0,
           "hand": "side", "amp_episode_seconds": 4.5}
    env = PointingVecEnv(8, clips, SimConfig().with_updates(**cfg))
    env.reset(seed=3, options={"init": "start"})
    recorded = np.array([c.movements[0].hold_end for c in clips])
    assert env.own_target.all()
    assert np.allclose(env.withdraw_at, recorded[env.clip_id])
    # other targets: withdraw_after_s after their movement began
    env = PointingVecEnv(64, clips, SimConfig().with_updates(**{**cfg, "clip_target_fraction": 0.0}))
    env.reset(seed=3, options={"init": "start"})
    assert not env.own_target.any() and np.all((env.withdraw_at >= 1.5) & (env.withdraw_at <= 3.0))


def test_a_config_without_withdrawal_draws_what_it_always_drew():
    from deixis.default_data import open_dataset

    clips = open_dataset("synthetic:sphere", progress=False).selection_clips("whole")[:4]
    base = {"mode": "amp", "target_source": "space", "hand": "side"}
    a, b = (PointingVecEnv(16, clips, SimConfig().with_updates(**base, **more)) for more in ({}, {"observe_withdrawal": True}))
    a.reset(seed=5)
    b.reset(seed=5)
    assert np.array_equal(a.target, b.target) and np.array_equal(a.clip_id, b.clip_id)
    assert np.isinf(b.withdraw_at).all()


def test_withdrawal_settings_are_checked():
    with pytest.raises(DeixisError, match="withdraw_fraction = 0.5 needs sim.observation.observe_withdrawal"):
        SimConfig().with_updates(withdraw_fraction=0.5)
    with pytest.raises(DeixisError, match="withdraw_after_s must be a"):
        SimConfig().with_updates(observe_withdrawal=True, withdraw_after_s=(3.0, 1.0))
    env = PointingVecEnv(1, None, {"mode": "amp"}, autoreset=False)
    env.reset(seed=0)
    with pytest.raises(DeixisError, match="does not observe the target's withdrawal"):
        env.withdraw()
    with pytest.raises(DeixisError, match="reset option withdraw given, but sim.observation.observe_withdrawal is false"):
        env.reset(options={"withdraw": 1.0})


class ApexThenRest:
    """A hand-written controller with a policy's interface: its action PD-tracks an apex pose toward its target
    while the target stands and the rest pose once it is withdrawn, a pure function of the observation as a
    trained policy's is. It stands in for a trained retracting policy, the behaviour `generate --hold` relies on."""

    def __init__(self, target, hand="right"):
        from deixis.sim.env import ActionMap
        from deixis.synth.pose import ApexSolver

        self.name = "apex-then-rest"
        self.sim_config = SimConfig().with_updates(**WITHDRAWING).to_dict()
        self.meta = {}
        actions = ActionMap(SimConfig.from_dict(self.sim_config).physics.action_widen)
        apex = ApexSolver().solve(np.asarray(target, float), hand, 0.6, 0.0, np.random.default_rng(0)).joints
        self.apex, self.rest = actions.to_actions(apex), actions.to_actions(humanoid().rest_pose())
        self.bit = PointingVecEnv(1, None, self.sim_config).layout["target_withdrawn"]

    def act(self, obs, deterministic=True):
        present = obs[:, self.bit] < 0.5
        return np.where(present, self.apex[None], self.rest[None]).astype(np.float32)


def test_generate_hold_gives_a_whole_gesture_that_ends_at_rest():
    from deixis.body import wrist_positions
    from deixis.outputs.gestures import REST_RADIUS_M, Request, generate

    target = np.array([1.5, -0.5, 0.7])  # low in front: a snap there keeps the controller standing
    plain = generate(ApexThenRest(target), [Request("g", target, "right")], 2.4)[0]
    held = generate(ApexThenRest(target), [Request("g", target, "right", hold=1.0)], 2.4)[0]
    meta = held.clip.meta
    assert meta["hold_s"] == 1.0 and plain.clip.meta["withdrawn_s"] is None
    assert meta["withdrawn_s"] == pytest.approx(held.apex_s + 1.0, abs=1 / 30 + 1e-9)
    assert held.phases["hold_end"] is not None and held.phases["end"] is not None
    # the segmenter's hold ends where the hand last stood still, around the withdrawal
    assert meta["withdrawn_s"] - 0.2 <= held.phases["hold_end"] <= meta["withdrawn_s"] + 0.5 < held.phases["end"] + 0.5
    # the file ends at rest: the pointing wrist within 5 cm of its rest position at the last frame
    wrist = wrist_positions(held.clip.joints, "right")
    rest = wrist_positions(humanoid().rest_pose()[None], "right")[0]
    assert np.linalg.norm(wrist[-1] - rest) <= REST_RADIUS_M
    assert held.clip.duration < meta["withdrawn_s"] + 3.0


@pytest.mark.slow  # 4 s: a generate run
def test_generate_hold_refuses_a_policy_that_cannot_retract(tmp_path):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "deixis.cli", "generate", "--target", "2", "-0.9", "1.45", "--out",
                          str(tmp_path / "g.npz"), "--hold", "1", "--policy", "dm4"], capture_output=True, text=True)
    assert out.returncode != 0 and len(out.stderr.strip().splitlines()) == 1
    assert "was not trained to retract" in out.stderr and not (tmp_path / "g.npz").exists()
    bad = subprocess.run([sys.executable, "-m", "deixis.cli", "generate", "--target", "2", "-0.9", "1.45", "--out",
                          str(tmp_path / "g.npz"), "--hold", "-1"], capture_output=True, text=True)
    assert bad.returncode != 0 and "--hold must be between 0 and 60 s" in bad.stderr


def test_a_targets_csv_may_give_each_row_its_hold(tmp_path):
    from deixis.errors import FormatError
    from deixis.outputs.gestures import read_targets_csv

    path = tmp_path / "t.csv"
    path.write_text("name,x,y,z,hold\na,2,-0.9,1.45,1.5\nb,2,0.9,1.45,\n")
    rows = read_targets_csv(path, hold=0.5)
    assert [r.hold for r in rows] == [1.5, 0.5]
    path.write_text("name,x,y,z,hold\na,2,-0.9,1.45,99\n")
    with pytest.raises(FormatError, match="line 2: hold 99 s of 'a' must be between 0 and 60 s"):
        read_targets_csv(path)


def test_the_live_session_retracts_on_the_delete_key_and_says_why_when_it_cannot():
    from deixis.body import wrist_positions
    from deixis.rl.policy import load_policy
    from deixis.outputs.live import KEY_DELETE, WITHDRAW_KEY, Goal, LiveSession

    target = np.array([1.5, -0.5, 0.7])
    session = LiveSession(ApexThenRest(target), [Goal(target, "right", "low")], episode_s=6.0)
    try:
        assert WITHDRAW_KEY in session.key_table and "Delete" in session.key_help
        for _ in range(30):
            session.step()
        rest = wrist_positions(humanoid().rest_pose()[None], "right")[0]
        out = np.linalg.norm(wrist_positions(session.qpos[None, 7:], "right")[0] - rest)
        assert session.state == "pointing" and out > 0.15
        session.handle_key(KEY_DELETE)
        session.step()
        assert session.state == "retracting" and not session.env.target_present()[0]
        for _ in range(45):
            session.step()
        assert np.linalg.norm(wrist_positions(session.qpos[None, 7:], "right")[0] - rest) < 0.05
        session.handle_key(0xFF)  # an unbound key changes nothing
        session.step()
        assert session.state == "retracting"
    finally:
        session.close()
    blind = LiveSession(load_policy("dm4"), [Goal(target, "right", "low")])
    try:
        assert WITHDRAW_KEY not in blind.key_table
        blind.withdraw()
        blind.step()
        assert blind.state == "pointing" and "dm4 cannot retract" in blind.status()
    finally:
        blind.close()


def test_the_browser_viewer_reads_the_withdrawal_out():
    pytest.importorskip("viser")
    from deixis.outputs.serve import BrowserViewer

    viewer = BrowserViewer("dm4", port=0, target=np.array([2.0, -0.9, 1.45]))  # not started: no server, no thread
    try:
        viewer.session.withdraw()
        viewer.session.step()
        assert "dm4 cannot retract: it was not trained to see a withdrawal" in viewer.readout_text()
    finally:
        viewer.session.close()


def test_an_evaluation_env_withdraws_only_on_request():
    from deixis.evaluation.protocol import policy_env, reset_at_rest

    policy = ApexThenRest(np.array([1.5, -0.5, 0.7]))
    policy.sim_config = {**policy.sim_config, "withdraw_fraction": 1.0}  # as a retracting policy trains
    env = policy_env(policy, 4)
    reset_at_rest(env, np.tile([2.0, -0.9, 1.45], (4, 1)), ["right"] * 4, np.full(4, 3.0))
    assert np.isinf(env.withdraw_at).all()
    reset_at_rest(env, np.tile([2.0, -0.9, 1.45], (4, 1)), ["right"] * 4, np.full(4, 3.0), withdraw=np.full(4, 1.0))
    assert np.allclose(env.withdraw_at, 1.0)


def test_the_training_check_reads_the_retraction_of_a_policy_that_sees_withdrawals():
    """The trainer's check: back within 5 cm of rest within 1.5 s of a withdrawal, for a controller that returns
    to rest on the cue and for the same one that ignores it."""
    from deixis.default_data import open_dataset
    from deixis.evaluation.training_check import retraction_check

    heldout = open_dataset("synthetic:sphere", progress=False).selection_clips("val360")[:6]
    retracting = ApexThenRest(np.array([1.5, -0.5, 0.7]))
    staying = ApexThenRest(np.array([1.5, -0.5, 0.7]))
    staying.rest = staying.apex  # the cue changes nothing
    back, stays = retraction_check(retracting, heldout), retraction_check(staying, heldout)
    assert back["heldout_retracted"] == 1.0 and back["heldout_rest_distance_m"] < 0.05
    assert stays["heldout_retracted"] == 0.0 and stays["heldout_rest_distance_m"] > 0.2

