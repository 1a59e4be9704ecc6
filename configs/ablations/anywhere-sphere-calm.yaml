# Why: the precision kernels are narrow next to the training noise. At action std 0.05 the pointing ray turns at about 60 degrees/s and the wrist moves at 0.6 m/s from the noise alone (benchmarks/hold_under_noise.py), a few degrees of jitter each step, so the last degrees of a point are paid for through a blur (docs/design.md D48). This stage continues the bundled anywhere-sphere on its own targets (uniform in elevation) with the noise brought down to std 0.02, after a critic warm-up, to see whether its bands sharpen without falls, where a longer run at the old noise fell behind the character (D45). It changes only the noise (docs/design.md D49).
base: anywhere-sphere-elevation.yaml
description: the bundled anywhere-sphere continued on targets uniform in elevation at action std 0.02, after a critic warm-up, its best check chosen on val_sphere
ppo:
  init_std: 0.02
  # at 0.02 the fixed 3e-4 step moved the policy by a KL of 30-2,000 an update and it fell within 0.1 M samples (D48)
  learning_rate: 3.0e-5
  desired_kl: 0.05
  critic_learning_rate: 3.0e-4  # the recipe's step: the adapted actor step (1e-6) starved the value regression (D51)
train:
  init_normalizer: freeze  # the policy's own statistics: updating them at the lower noise shrank them by 13 % (D50)
  init_policy: runs/anywhere-sphere-elevation/policy_best.pt  # the anywhere-sphere bundled in its day (deixis train configs/ablations/anywhere-sphere-elevation.yaml --out runs/anywhere-sphere-elevation)
  total_samples: 1_000_000
  critic_warmup_iterations: 30
