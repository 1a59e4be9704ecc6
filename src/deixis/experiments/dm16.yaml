# DM-16 (paper, section IV): dm32 on 16 front clips.
base: dm32
description: DeepMimic on 16 front clips, target as input, no task reward
data:
  selection: dm16
