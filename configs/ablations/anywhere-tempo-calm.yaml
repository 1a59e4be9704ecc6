# Why: the hold terms of D42 and D46 paid almost nothing while they trained. At the training noise (action std 0.05), the pointing wrist moves at 0.64 m/s (median) through the hold on val360 and the pointing ray turns at 63 degrees/s, against 0.031 m/s and 3.2 degrees/s for the same policy's mean actions (benchmarks/hold_under_noise.py), so a stillness kernel of 0.05 or 0.02 m/s paid 0.002 of its weight or less and taught nothing about the mean's corrections and drift. Here the noise is brought down to std 0.02 (the ray turns at 26 degrees/s from the noise alone) and the hold's stillness reads the pointing ray's own turn with a kernel of that width (30 degrees/s), so that a drift or a correction of the mean costs a share of the term that the policy can learn from. Started from anywhere-tempo-hold-strong's best check, as anywhere-tempo-still was (docs/design.md D48).
base: anywhere-tempo-still.yaml
description: anywhere-tempo-still with the action noise at std 0.02 and the hold's stillness read on the pointing ray's turn (sd 30 degrees/s), started from anywhere-tempo-hold-strong's best check
ppo:
  init_std: 0.02
  # at 0.02 the fixed 3e-4 step moved the policy by a KL of 30-2,000 an update and it fell within 0.1 M samples (D48)
  learning_rate: 3.0e-5
  desired_kl: 0.05
  critic_learning_rate: 3.0e-4  # the recipe's step: the adapted actor step (1e-6) starved the value regression (D51)
sim:
  reward:
    hold_stillness: ray
    hold_ray_rate_sd_deg: 30.0
train:
  init_normalizer: freeze  # the policy's own statistics: updating them at the lower noise shrank them by 13 % (D50)
  total_samples: 1_200_000
