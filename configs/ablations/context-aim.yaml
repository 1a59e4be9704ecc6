# context-timed without its task onset: which of its two changes gave what (docs/design.md D26).
base: context-timed.yaml
description: context-precise plus the aim observation
sim:
  reward:
    task_onset_s: 0.0
