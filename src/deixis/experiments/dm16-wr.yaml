# DM-16-wr (paper, section IV): DM-16 plus the pointing task reward, weighted 0.7 imitation / 0.3 task
# (DeepMimic's task weights). The target is an extra policy input as in every DM experiment.
name: dm16-wr
description: DeepMimic on 16 front clips with the pointing task reward (0.7 / 0.3)
data:
  source: dataset
  selection: dm16
sim:
  mode: deepmimic
  nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  w_imitation: 0.7
  w_task: 0.3
  rsi_probability: 0.9
  target_source: clip
ppo:
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  activation: elu
  init_std: 0.2  # 0.05 with Adam: every update moved the mean by a large fraction of a std (README)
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
