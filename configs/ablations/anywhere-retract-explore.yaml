# anywhere-retract with twice the action noise (std 0.1): after 1.4 M samples anywhere-retract's actions barely depended on the withdrawal cue (mean |change| 0.008), though switching to the rest pose on the cue is paid more by both the task and the style reward (docs/design.md D31); more noise tries more of the way down.
base: anywhere-retract.yaml
description: anywhere-retract with action std 0.1
ppo:
  init_std: 0.1
