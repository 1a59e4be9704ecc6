# Why: anywhere reached its target in 0.3 s, people in 0.6-1.0 s (docs/design.md D26).
base: anywhere
description: anywhere-aim plus a task onset of 0.7 s (no task reward before a person would reach the apex)
sim:
  reward:
    task_onset_s: 0.7
