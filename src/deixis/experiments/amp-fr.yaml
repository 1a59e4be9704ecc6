# AMP-fr (paper, section IV): AMP style on front clips cut to the raise, plus the pointing task reward, 0.5 / 0.5.
description: AMP on front clips (raising phase) with the pointing task reward (0.5 / 0.5)
data:
  source: dataset
  selection: amp_fr
sim:
  mode: amp
  physics:
    nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  episode:
    rsi_probability: 0.9
  reward:
    w_style: 0.5
    w_task: 0.5
    w_tracking: 0.0  # the tracking term off (docs/design.md D29)
  goal:
    target_source: clip
  amp:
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
  input_noise: 0.02  # without it D tells plain PD tracking from the clips (benchmarks/amp_discriminator_pd.py)
train:
  num_envs: 64
  steps_per_iteration: 64
  total_samples: 3_000_000
  checkpoint_every: 10
  eval_every: 50  # deterministic evaluation, logged (every 200k samples)
  seed: 0
