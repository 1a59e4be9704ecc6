"""The default dataset's clips and the simulated body agree: plain PD tracking of the held-out test movements
(no learning) completes every one of them upright with a high imitation reward.

The default dataset is the shipped copy, which every command opens. The generator's own output depends on the
machine in its last bits, and a segmentation boundary can move by a frame: regenerated on an AMD EPYC with
MuJoCo 4.2, test movement 1 came out one frame longer and plain PD tracking of it fell (mean imitation reward
0.936 against the shipped copy's 0.941)."""

import pytest

from deixis.default_data import default_dataset
from deixis.sim import SimConfig
from deixis.sim.pd_tracking import track


@pytest.mark.slow
def test_pd_tracking_completes_every_test_clip_upright():
    clips = default_dataset(progress=False).selection_clips("test")
    result = track(clips, SimConfig())
    assert result["episodes"] == len(clips) == 12
    assert result["completed"] == 12 and result["fell"] == 0 and result["physics_failures"] == 0
    assert result["mean_imitation"] > 0.9 and result["mean_episode_s"] > 1.0
