# anywhere-retract with the task paid from 0.8 s after the movement began (the recordings rise in 0.74 s), so that when the arm arrives is left to the style reward: anywhere snaps up in 0.53 s (docs/design.md D26, D31).
base: anywhere-retract.yaml
description: anywhere-retract with the task paid from 0.8 s after the movement began
sim:
  reward:
    task_onset_s: 0.8
