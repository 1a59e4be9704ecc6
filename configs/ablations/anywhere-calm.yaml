# Why: at the training noise (std 0.05) the pointing ray jitters by about 55 degrees/s through a hold (D48), and continuing the sphere policy at std 0.02 with the fine-tuning step of D48-D51 lowered its median angle in 8 of val_sphere's 10 regions and its p90 in all ten, with no falls (D49). This asks the same of the default: the bundled anywhere continued on its own targets at std 0.02, the actor's step adapted to a KL of 0.05 from 3e-5, the critic at the recipe's 3e-4, after a critic warm-up; the observation statistics stay the policy's (docs/design.md D53).
base: anywhere
description: the bundled anywhere continued for 1.0 M samples at action std 0.02 (adapted actor step, the critic at 3e-4, frozen observation statistics)
ppo:
  init_std: 0.02
  learning_rate: 3.0e-5
  desired_kl: 0.05
  critic_learning_rate: 3.0e-4
train:
  init_policy: anywhere
  total_samples: 1_000_000
  critic_warmup_iterations: 30
