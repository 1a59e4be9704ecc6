"""Goals anywhere around the character: the ``space`` target source, the ``side`` hand rule, the held-out guard
over a space, and the trainer's check on val360 (never on a test split)."""

import numpy as np
import pytest

from deixis.body import HANDS
from deixis.errors import DeixisError
from deixis.experiments import load_experiment
from deixis.sim import PointingVecEnv, SimConfig
from deixis.pointing import elevation_band, elevation_deg, rest_eye
from deixis.sim.goals import FLOOR_CLEARANCE_M, in_space, sample_elevation_targets, sample_space_targets, side_hands

SPACE = {"mode": "amp", "target_source": "space", "hand": "side", "target_jitter": 0.2}


def test_space_targets_cover_every_direction_and_stay_inside():
    rng = np.random.default_rng(0)
    pts = sample_space_targets(rng, 20000, (-180, 180), (0.4, 6.0), (0.0, 3.0))
    assert in_space(pts, (-180, 180), (0.4, 6.0), (0.0, 3.0)).all()
    az = np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))
    counts = np.histogram(az, bins=8, range=(-180, 180))[0]
    assert counts.min() > 0.9 * len(pts) / 8  # uniform in azimuth: the back as often as the front
    dist = np.hypot(pts[:, 0], pts[:, 1])
    assert np.median(dist) == pytest.approx(np.sqrt(0.4 * 6.0), rel=0.05)  # log-uniform in distance
    assert not in_space(np.array([[0.2, 0.0, 1.0], [1.0, 0.0, 3.5], [7.0, 0.0, 1.0]]),
                        (-180, 180), (0.4, 6.0), (0.0, 3.0)).any()
    assert in_space(np.array([[-1.0, 0.1, 1.0]]), (-90, 90), (0.4, 6.0), (0.0, 3.0)).sum() == 0  # behind


def test_elevation_targets_fill_every_band_alike_where_heights_uniform_starve_the_top():
    rng = np.random.default_rng(0)
    by_height = sample_space_targets(rng, 20000, (-180, 180), (0.4, 6.0), (0.0, 3.0))
    by_elevation = sample_elevation_targets(rng, 20000, (-180, 180), (0.4, 6.0), (-75.0, 75.0), rest_eye())
    share_above_50 = [np.mean(elevation_deg(p) >= 50.0) for p in (by_height, by_elevation)]
    assert share_above_50[0] < 0.1  # about 9 %: why the elevation draw exists
    assert share_above_50[1] == pytest.approx(25 / 150, abs=0.015)  # uniform over -75..+75
    el = elevation_deg(by_elevation)
    assert el.min() >= -75.0 - 1e-9 and el.max() <= 75.0 + 1e-9
    assert by_elevation[:, 2].min() >= FLOOR_CLEARANCE_M - 1e-9  # a steep downward ray ends on the floor
    steep = by_elevation[el < -60.0]
    assert np.mean(np.isclose(steep[:, 2], FLOOR_CLEARANCE_M)) > 0.5  # most of them: the floor at one's feet
    assert {elevation_band(p) for p in by_elevation[:200]} == {"below_-40", "-40_to_-10", "-10_to_20", "20_to_50",
                                                               "above_50"}


def test_env_draws_elevation_targets_when_asked(synthetic_dataset):
    clips = synthetic_dataset.selection_clips("anywhere")
    cfg = SimConfig().with_updates(**SPACE, target_elevation_deg=(40.0, 75.0), clip_target_fraction=0.0)
    env = PointingVecEnv(256, clips, cfg)
    _, info = env.reset(seed=1, options={"init": "start"})
    el = elevation_deg(info["target"])
    assert el.min() >= 40.0 - 1e-6 and el.max() <= 75.0 + 1e-6
    with pytest.raises(DeixisError, match="target_elevation_deg"):
        SimConfig().with_updates(target_elevation_deg=(60.0, 20.0))


def test_side_rule_picks_the_hand_on_the_targets_side():
    hands = side_hands(np.array([[1.0, 0.8, 1.0], [1.0, -0.8, 1.0], [-1.0, 0.5, 1.0], [-1.0, -0.5, 1.0]]))
    assert [HANDS[h] for h in hands] == ["left", "right", "left", "right"]


def test_env_mixes_clip_targets_with_targets_anywhere(synthetic_dataset):
    clips = synthetic_dataset.selection_clips("anywhere")
    n = 512
    env = PointingVecEnv(n, clips, SimConfig().with_updates(**SPACE))
    _, info = env.reset(seed=3, options={"init": "start"})
    target, hand = info["target"], info["hand"]
    clip_targets = env.reference.targets[env.clip_id]
    own = np.all(np.abs(target - clip_targets) <= 0.1 + 1e-9, axis=1)  # the clip's target, jittered in 0.2 m
    assert 0.4 < own.mean() < 0.6  # clip_target_fraction 0.5
    assert np.all(hand[own] == env.reference.hand[env.clip_id[own]])  # a clip's target keeps the clip's hand
    drawn = ~own
    az = np.degrees(np.arctan2(target[drawn, 1], target[drawn, 0]))
    assert (np.abs(az) > 90).mean() > 0.4  # half of the drawn targets are behind the character
    crossed = hand[drawn] != side_hands(target[drawn])
    assert 0.12 < crossed.mean() < 0.28  # cross_hand_fraction 0.2
    assert in_space(target[drawn], (-180, 180), (0.4, 6.0), (0.0, 3.0)).all()
    # Given goals are used exactly, whatever the source.
    _, info = env.reset(seed=3, options={"target": [-1.0, 1.0, 1.0], "hand": "right"})
    assert np.allclose(info["target"], [-1.0, 1.0, 1.0]) and (info["hand"] == HANDS.index("right")).all()
    env.close()


def test_space_settings_are_checked():
    with pytest.raises(DeixisError, match="target_distance"):
        SimConfig().with_updates(target_distance=(0.0, 3.0))
    with pytest.raises(DeixisError, match="target_azimuth_deg"):
        SimConfig().with_updates(target_azimuth_deg=(-200.0, 10.0))
    with pytest.raises(DeixisError, match="target_height"):
        SimConfig().with_updates(target_height=(2.0, 1.0))
    with pytest.raises(DeixisError, match="cross_hand_fraction"):
        SimConfig().with_updates(cross_hand_fraction=1.5)


def test_heldout_guard_knows_a_trained_space():
    from deixis.evaluation.protocol import IN_REGION, NEVER_SEEN, EvalEpisode, heldout_status

    class Meta:  # what a policy file records of its training
        name = "p"
        meta = {"train_targets": [[2.0, -0.9, 1.45]], "sim_config": SimConfig().with_updates(**SPACE).to_dict()}

    episodes = [EvalEpisode("behind", np.array([-1.5, -1.0, 1.2]), "right", None, 0.0),
                EvalEpisode("too high", np.array([1.0, 0.0, 3.6]), "right", None, 0.0)]
    assert heldout_status(Meta, episodes).per_episode == [IN_REGION, NEVER_SEEN]

    class ByElevation:  # the same space drawn by elevation: 3.6 m high at 1 m is 62 degrees up, inside +-75
        name = "q"
        meta = {"train_targets": [], "sim_config": SimConfig().with_updates(
            **SPACE, target_elevation_deg=(-75.0, 75.0)).to_dict()}

    steep = EvalEpisode("straight up", np.array([0.3, 0.0, 5.0]), "right", None, 0.0)  # 83 degrees up
    assert heldout_status(ByElevation, episodes + [steep]).per_episode == [IN_REGION, IN_REGION, NEVER_SEEN]


def test_the_anywhere_experiment_checks_on_val360_and_a_test_split_is_refused(tmp_path):
    exp = load_experiment("anywhere")
    assert exp.train.eval_split == "val360" and exp.data.selection == "anywhere"
    assert (exp.sim.goal.target_source, exp.sim.goal.hand, exp.sim.reward.pointing_rule) == ("space", "side", "eye_fingertip")
    bad = tmp_path / "bad.yaml"
    bad.write_text("train:\n  eval_split: test360\n")
    with pytest.raises(DeixisError, match="test split"):
        load_experiment(bad)
