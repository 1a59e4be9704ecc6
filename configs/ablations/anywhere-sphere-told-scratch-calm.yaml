# Why: the second and last stage of D68's recipe, as D65's: anywhere-sphere-told-scratch's best check at the calm stages' noise and step (D48-D51), the discriminator still told the target. It changes only that from anywhere-sphere-track-scratch-calm (docs/design.md D68).
base: anywhere-sphere-track-scratch-calm.yaml
description: anywhere-sphere-told-scratch continued for 1.0 M samples at action std 0.02 from its best val_sphere check
sim:
  amp:
    condition_on_target: true
train:
  init_policy: runs/anywhere-sphere-told-scratch/policy_best.pt  # deixis train configs/ablations/anywhere-sphere-told-scratch.yaml --out runs/anywhere-sphere-told-scratch
