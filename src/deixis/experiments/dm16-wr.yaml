# DM-16-wr (paper, section IV): dm16 with the pointing task reward beside imitation.
base: dm16
description: DeepMimic on 16 front clips with the pointing task reward (0.7 / 0.3)
sim:
  reward:
    w_tracking: 0.7
    w_task: 0.3
