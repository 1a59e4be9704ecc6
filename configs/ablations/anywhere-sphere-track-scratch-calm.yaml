# Why: the second and last stage of D65's recipe: anywhere-sphere-track-scratch's best check at the calm stages' noise and step (action std 0.02, an adapted actor step, the critic at 3e-4, frozen observation statistics, a critic warm-up: D48-D51), which sharpened every earlier policy's last degrees (D49, D55). It changes only those (docs/design.md D65).
base: anywhere-sphere-track-scratch.yaml
description: anywhere-sphere-track-scratch continued for 1.0 M samples at action std 0.02 from its best val_sphere check
ppo:
  init_std: 0.02
  learning_rate: 3.0e-5
  desired_kl: 0.05
  critic_learning_rate: 3.0e-4
train:
  init_policy: runs/anywhere-sphere-track-scratch/policy_best.pt  # deixis train configs/ablations/anywhere-sphere-track-scratch.yaml --out runs/anywhere-sphere-track-scratch
  total_samples: 1_000_000
  critic_warmup_iterations: 30
