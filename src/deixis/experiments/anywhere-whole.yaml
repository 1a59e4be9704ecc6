# anywhere-whole: the candidate default of round three (issues "Move like a person" and "Up and down"):
# anywhere plus the sphere dataset's whole movements as the style prior, the withdrawal cue and rest reward, and
# the task paid from 0.8 s (the recordings rise in 0.74 s) (docs/design.md D31). Not bundled: it has not been trained yet.
name: anywhere-whole
description: anywhere on the sphere dataset, whole gestures (raise, hold, retraction on the target's withdrawal), task paid from 0.8 s
data:
  source: dataset
  dataset: synthetic:sphere  # the paper's movements with skewed strokes, plus elevations -75..+75 degrees
  selection: whole  # whole movements: the style prior sees holds and retractions, not only raises
sim:
  mode: amp
  nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  w_imitation: 0.5
  w_task: 0.5
  pointing_rule: eye_fingertip
  w_precision: 0.3
  precision_sd_deg: 10.0
  precision_ray: rule
  observe_aim: true
  # Tempo: the task pays from 0.8 s after the movement toward the target began, so that when to arrive is left to
  # the style prior (the default, paid from the first step, rose in 0.5 s at 1.8x people's peak wrist speed).
  task_onset_s: 0.8
  # A whole gesture: half the episodes withdraw their target (a clip's own target when its person retracted,
  # any other 1.8-3.2 s after the movement began); the policy sees the withdrawal and is paid for rest after it.
  observe_withdrawal: true
  withdraw_fraction: 0.5
  withdraw_after_s: [1.8, 3.2]
  # Half the episodes start at a clip's first frame (at rest), not the 0.9 of amp-fr: with 0.9 only 3.5% of
  # episodes began at rest with a target behind, and after 2 M samples the policy pointed 70-87 deg off
  # behind, its pelvis never turning (evaluation starts every episode at rest).
  rsi_probability: 0.5
  target_source: space
  clip_target_fraction: 0.5
  target_azimuth_deg: [-180, 180]
  target_distance: [0.4, 6.0]
  target_height: [0.0, 3.0]
  target_jitter: 0.2
  hand: side
  cross_hand_fraction: 0.2
  amp_frames: 2
  amp_episode_seconds: 4.5  # reaction, raise, hold and retraction (2.4 s on average in Table II, after the reaction)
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
  total_samples: 6_000_000
  checkpoint_every: 10
  eval_every: 50  # deterministic evaluation on val360, logged (every 200k samples)
  eval_split: val360
  update_threads: 1  # one thread everywhere: the same weights on any machine (and two runs side by side)
  seed: 0
