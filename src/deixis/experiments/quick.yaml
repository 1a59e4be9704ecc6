# quick: a smoke run of the whole pipeline in under a minute; it learns nothing useful.
description: smoke run (under a minute) on the dm4 clips
data:
  source: dataset
  selection: dm4
sim:
  mode: deepmimic
  physics:
    nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  reward:
    w_tracking: 0.7
    w_task: 0.3
ppo:
  actor_hidden: [64, 64]
  critic_hidden: [64, 64]
  epochs: 2
  minibatch_size: 512
train:
  num_envs: 16
  steps_per_iteration: 32
  total_samples: 8192
  checkpoint_every: 4
  seed: 0
  eval_episodes: 4
