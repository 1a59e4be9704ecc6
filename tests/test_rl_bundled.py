"""The trained policies shipped in the package load without the trainer and point: from rest, toward held-out
targets, each raises the pointing reward well above where it started (zero actions leave it where it was)."""

import numpy as np
import pytest

from deixis.evaluation.protocol import heldout_episodes, rollout_from_rest
from deixis.rl.policy import bundled_policies, load_policy


def test_priority_policies_are_bundled():
    assert {"dm32", "amp-fr"} <= set(bundled_policies())


@pytest.fixture(scope="module")
def episodes(synthetic_dataset):
    return heldout_episodes(synthetic_dataset, "val")[:2]


@pytest.mark.parametrize("name", bundled_policies())
def test_bundled_policy_loads_and_points_from_rest(name, episodes):
    policy = load_policy(name)
    assert policy.name == name
    assert policy.meta["samples"] > 0 and len(policy.meta["train_targets"]) > 0
    assert ("phase" in policy.obs_layout) == (policy.sim_config["mode"] == "deepmimic")
    roll = rollout_from_rest(policy, np.stack([e.target for e in episodes]), [e.hand for e in episodes],
                             np.array([e.duration for e in episodes]), np.full(len(episodes), 45))
    gain = np.nanmax(roll.rewards, axis=1) - roll.rewards[:, 0]  # 1.5 s from rest
    assert not roll.fell.any() and gain.min() > 0.03 and gain.mean() > 0.1, gain


@pytest.mark.parametrize("name", bundled_policies())
def test_a_bundled_policys_old_reward_keys_load_silently_as_their_new_names(name):
    """The files embed the config they trained with, under the key names of their day (w_imitation): it is read
    without a note (nobody can edit a policy file) and means what it meant."""
    import warnings

    from deixis.sim.config import SimConfig

    stored = load_policy(name).sim_config
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        config = SimConfig.from_stored(stored)
    if "reward" in stored:  # written since the config was nested: its keys are today's names
        assert config.reward.w_style == stored["reward"]["w_style"]
        assert config.reward.w_task == stored["reward"]["w_task"]
        assert config.tracking_weight == stored["reward"]["w_tracking"]
        return
    weight = stored.get("w_imitation", 0.7)  # the day's default where the file left it out
    if stored["mode"] == "amp":
        assert (config.reward.w_style, config.tracking_weight) == (weight, stored.get("w_tracking", 0.0))
    else:
        assert config.tracking_weight == weight
    assert config.reward.w_task == stored["w_task"]
