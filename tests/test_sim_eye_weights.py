"""Observer eye weights in training (sim.context.observer_eye_weights): the legibility reward and the observer precision
term average the bayes observer's reading over a set of eye weights instead of the viewpoint's own alone, or take
the worst of them (sim.context.observer_combine: min)."""

import re

import numpy as np
import pytest

from deixis.errors import DeixisError
from deixis.sim import PointingVecEnv, SimConfig
from deixis.sim.demo_clips import pointing_clip


@pytest.fixture(scope="module")
def clips():
    return [pointing_clip("right", elevation=1.5), pointing_clip("left", elevation=1.2, abduction=0.5)]


def observer_terms(clips, **sim):
    """(legibility, precision) per step and env of 4 envs PD-tracking their clips toward the apex, with
    distractors 10 deg around each clip's own target."""
    config = SimConfig().with_updates(mode="deepmimic", context_objects=4, context_separation_deg=(10.0,), w_legibility=0.3,
                       w_precision=0.3, precision_ray="observer", **sim)
    env = PointingVecEnv(4, clips, config, autoreset=False)
    env.reset(seed=5, options={"clip": [0, 1, 0, 1], "init": "start"})
    legible, precise = [], []
    for _ in range(36):
        _, _, _, _, info = env.step(env.reference_tracking_action())
        legible.append(info["reward_legibility"])
        precise.append(info["reward_precision"])
    return np.array(legible), np.array(precise)


def test_the_terms_average_the_readings_at_each_weight(clips):
    own = observer_terms(clips)
    at_half = observer_terms(clips, observer_eye_weights=[0.5])  # the facing viewpoint's own weight
    arm, eye = observer_terms(clips, observer_eye_weights=[0.0]), observer_terms(clips, observer_eye_weights=[1.0])
    both = observer_terms(clips, observer_eye_weights=[0.0, 1.0])
    for k in range(2):
        np.testing.assert_array_equal(at_half[k], own[k])
        np.testing.assert_allclose(both[k], (arm[k] + eye[k]) / 2, rtol=1e-12)
        # the two readings differ: the demo clips' arm and eye lines do not coincide
        assert np.abs(arm[k] - eye[k]).max() > 0.05


def test_the_worst_reading_pays_only_what_every_observer_reads(clips):
    arm, eye = observer_terms(clips, observer_eye_weights=[0.0]), observer_terms(clips, observer_eye_weights=[1.0])
    worst = observer_terms(clips, observer_eye_weights=[0.0, 1.0], observer_combine="min")
    for k in range(2):
        np.testing.assert_array_equal(worst[k], np.minimum(arm[k], eye[k]))
        assert (worst[k] < (arm[k] + eye[k]) / 2 - 0.01).any()  # not the mean
    with pytest.raises(DeixisError, match="observer_combine"):
        SimConfig().with_updates(observer_combine="median")


@pytest.mark.parametrize("weights", [[1.5], [-0.1], ["eye"], 0.5, [True]])
def test_bad_eye_weights_are_refused_in_one_line(weights):
    with pytest.raises(DeixisError, match=re.escape("sim.context.observer_eye_weights must be a list of weights in [0, 1]")) as err:
        SimConfig().with_updates(**{"observer_eye_weights": weights})
    assert "\n" not in str(err.value)
