# Why: on sighting references context-sighting brought its arm line 10 degrees nearer its eye line in 2.0 M samples (22.5 to 12.9 at the apex) and its worst case at 10 degrees from 0.07 to 0.33, still moving when it stopped. This continues it, changing nothing else, after a critic warm-up (docs/design.md D47).
base: context-sighting.yaml
description: context-sighting continued for 2.0 M more samples from its last policy
train:
  init_policy: runs/context-sighting/policy.pt  # deixis train configs/ablations/context-sighting.yaml --out runs/context-sighting
