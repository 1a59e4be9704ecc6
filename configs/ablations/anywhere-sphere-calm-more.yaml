# Why: at std 0.02 anywhere-sphere-calm brought all nine of the issue's table targets within 5 degrees and 94.2 % of the sweep's targets within 5 degrees for |azimuth| <= 150 (84.3 % over all 216), against 81.0 % and 70.8 % for the bundled file, and its checks were still rising. This continues its best check for 1.0 M more, changing nothing else (docs/design.md D55).
base: anywhere-sphere-calm.yaml
description: anywhere-sphere-calm continued for 1.0 M more samples from its best val_sphere check
train:
  init_policy: runs/anywhere-sphere-calm/policy_best.pt  # deixis train configs/ablations/anywhere-sphere-calm.yaml --out runs/anywhere-sphere-calm
