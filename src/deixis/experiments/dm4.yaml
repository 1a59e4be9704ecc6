# DM-4 (paper, section IV): dm32 on 4 front clips.
base: dm32
description: DeepMimic on 4 front clips, target as input, no task reward
data:
  selection: dm4
