# Why: a jittered task target and the clip's own target asked for two apexes at once (docs/design.md D29).
base: anywhere-track.yaml
description: anywhere-track with its clips' own targets unjittered (target_jitter 0)
sim:
  goal:
    target_jitter: 0.0
