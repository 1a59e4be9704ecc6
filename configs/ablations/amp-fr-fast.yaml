# Why: about 1.5x less computing per sample than amp-fr (docs/design.md D24).
base: amp-fr-coarse.yaml
description: amp-fr on the coarser physics step, with a smaller discriminator and 3 PPO epochs (1.5x samples/s)
ppo:
  epochs: 3
amp:
  hidden: [512, 256]
