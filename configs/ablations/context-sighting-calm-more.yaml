# Why: at std 0.02 context-sighting-calm raised its worst case at 10 degrees from 0.45 to 0.69 and at 20 degrees from 0.74 to 0.92 in 1.0 M samples, its cues 7.3-8.0 degrees apart, and its checks were still rising. This continues its last policy for 1.0 M more, changing nothing else (docs/design.md D54).
base: context-sighting-calm.yaml
description: context-sighting-calm continued for 1.0 M more samples from its last policy
train:
  init_policy: runs/context-sighting-calm/policy.pt  # deixis train configs/ablations/context-sighting-calm.yaml --out runs/context-sighting-calm
