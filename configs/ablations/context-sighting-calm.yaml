# Why: after 4.0 M samples on sighting references, context-sighting-more brought its arm line to 8.0 degrees from its eye line, but both lines sit 8-11 degrees from the target, so the worst case lacks the common line's precision (D47). At the training noise (std 0.05) the pointing ray jitters by about 60 degrees/s, a few degrees a step (D48), so that precision is paid for through a blur. This continues its last policy at std 0.02, with D48-D51's fine-tuning step: a smaller adapted actor step, the critic at the recipe's step, the observation statistics frozen (docs/design.md D52).
base: context-sighting-more.yaml
description: context-sighting-more continued for 1.0 M samples at action std 0.02 (adapted actor step, the critic at 3e-4, frozen observation statistics)
ppo:
  init_std: 0.02
  learning_rate: 3.0e-5
  desired_kl: 0.05
  critic_learning_rate: 3.0e-4
train:
  init_normalizer: freeze
  init_policy: runs/context-sighting-more/policy.pt  # deixis train configs/ablations/context-sighting-more.yaml --out runs/context-sighting-more
  total_samples: 1_000_000
