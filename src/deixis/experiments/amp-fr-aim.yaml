# amp-fr-aim: amp-fr-precise plus the aim observation (sim.observe_aim: the forearm ray's unit direction and
# the wrist -> target direction, in the heading frame), the pair that made anywhere-aim learn the last degrees
# faster than anywhere-precise (docs/design.md D25). Everything else is amp-fr-precise's:
# amp-fr-precise: amp-fr plus the precision term (sim.w_precision 0.3 at sd 10 deg on the forearm ray), to
# learn the last degrees sooner: the paper's reward pays 0.0055 per degree near the target, the Gaussian term
# 0.03-0.06 per degree from 3 to 20 deg off (docs/design.md D25). Everything else is amp-fr's:
# AMP-fr (paper, section IV): Adversarial Motion Priors on front-target clips cut to the raising phase, with the
# pointing task reward; style (w_I, via the discriminator) and task (w_G) weighted 0.5 / 0.5 as in AMP.
# No phase input: the discriminator judges motion, not timing. Episodes last 2 s (RSI into a raise, then hold).
name: amp-fr-aim
description: amp-fr-precise plus the aim observation (the forearm ray and the direction to the target)
data:
  source: dataset
  selection: amp_fr
sim:
  mode: amp
  nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  w_imitation: 0.5
  w_task: 0.5
  w_precision: 0.3
  precision_sd_deg: 10.0
  precision_ray: rule
  observe_aim: true
  rsi_probability: 0.9
  target_source: clip
  amp_frames: 2
  amp_episode_seconds: 2.0  # raise, then keep pointing: the references end at the apex, the task goes on
ppo:
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  activation: elu
  init_std: 0.05
  learn_std: false
  learning_rate: 3.0e-4
  gamma: 0.95
  gae_lambda: 0.95
  clip_ratio: 0.2
  epochs: 5
  minibatch_size: 512
  action_bound_coef: 10.0
amp:
  hidden: [1024, 512]
  learning_rate: 1.0e-4
  gradient_penalty: 10.0
  logit_weight_decay: 0.01
  batch_size: 512
  steps_per_iteration: 8
  replay_size: 100_000
  replay_fraction: 0.5
  # Instance noise of 2 cm / 0.02 rad (0.2 per s on velocities): without it D tells plain PD tracking of the
  # references from them at 95.5% on held-out clips (74% with it; benchmarks/amp_discriminator_pd.py).
  input_noise: 0.02
train:
  num_envs: 64
  steps_per_iteration: 64
  total_samples: 3_000_000
  checkpoint_every: 10
  eval_every: 50  # deterministic evaluation, logged (every 200k samples)
  seed: 0
