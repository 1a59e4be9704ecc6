"""The default dataset's clips and the simulated body agree: plain PD tracking of the held-out test movements
(no learning) completes every one of them upright with a high imitation reward.

The default dataset is the shipped copy, which every command opens. The generator's own output depends on the
machine in its last bits, and a segmentation boundary can move by a frame: regenerated on an AMD EPYC with
MuJoCo 4.2, test movement 1 came out one frame longer and plain PD tracking of it fell (mean imitation reward
0.936 against the shipped copy's 0.941)."""

import numpy as np
import pytest

from deixis.default_data import default_dataset
from deixis.sim import PointingVecEnv


@pytest.mark.slow
def test_pd_tracking_completes_every_test_clip_upright():
    clips = default_dataset(progress=False).selection_clips("test")
    n = len(clips)
    env = PointingVecEnv(n, clips, autoreset=False)
    env.reset(seed=0, options={"clip": list(range(n)), "init": "start"})
    alive = np.ones(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    imitation = []
    for _ in range(1000):
        *_, terminated, truncated, info = env.step(env.reference_tracking_action())
        imitation.append(np.where(alive, info["reward_imitation"], np.nan))
        fell |= alive & terminated
        alive &= ~(terminated | truncated)
        if not alive.any():
            break
    env.close()
    assert not alive.any() and not fell.any()
    assert np.nanmean(imitation) > 0.9
