# DM-32 (paper, section IV): DeepMimic imitation of 32 front clips; the target is a policy input, no task reward.
description: DeepMimic on 32 front clips, target as input, no task reward
data:
  source: dataset
  selection: dm32
sim:
  mode: deepmimic
  physics:
    nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  episode:
    rsi_probability: 0.9
  reward:
    w_tracking: 1.0
    w_task: 0.0
  goal:
    target_source: clip
ppo:
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  activation: elu
  init_std: 0.2  # 0.05 did not learn here: each update moved the mean by much of a std
  learn_std: false
  learning_rate: 1.0e-4
  gamma: 0.95
  gae_lambda: 0.95
  clip_ratio: 0.2
  epochs: 5
  minibatch_size: 512
  action_bound_coef: 10.0
train:
  num_envs: 64
  steps_per_iteration: 128
  total_samples: 3_000_000
  checkpoint_every: 10
  eval_every: 25  # deterministic evaluation, logged (every 200k samples)
  seed: 0
