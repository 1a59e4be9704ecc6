# amp-fr-fast: amp-fr with about 1.5x less computing per sample (the speed issue's training candidate).
# AMP-fr (paper, section IV): Adversarial Motion Priors on front-target clips cut to the raising phase, with the
# pointing task reward; style (w_I, via the discriminator) and task (w_G) weighted 0.5 / 0.5 as in AMP.
# Three changes, each where the time went (benchmarks/train_throughput.py, AMD EPYC, 2 cores: rollout 0.67 s,
# update 1.07 s per 4,096 samples; the update's matrix products already run near the core's peak, so only less
# arithmetic makes it faster):
#  - physics 1/150 s x 5 with half the PD damping outside the torque limits (amp-fr-coarse; README "Simulation");
#  - a discriminator of 512 x 256 instead of 1024 x 512 (a quarter of its products);
#  - 3 PPO epochs instead of 5.
name: amp-fr-fast
description: amp-fr on the coarser physics step, with a smaller discriminator and 3 PPO epochs (1.5x samples/s)
data:
  source: dataset
  selection: amp_fr
sim:
  mode: amp
  nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  timestep: 0.006666666666666667
  substeps: 5
  pd_unclamped_damping: 0.5
  w_imitation: 0.5
  w_task: 0.5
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
  epochs: 3
  minibatch_size: 512
  action_bound_coef: 10.0
amp:
  hidden: [512, 256]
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
