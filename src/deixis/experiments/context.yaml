# context (bundled; the context-track run, this file but for its name):
# context-track: context-timed (bundled as context until 2026-12-20) plus the tracking term (sim.w_tracking 0.25): in episodes
# that point at their clip's own target, DeepMimic's imitation reward against the clip, beside the style reward.
# Why: context's style distance (9.3 cm, 2 cm allowed over amp-fr's 6.7) is mostly its pointing wrist, 28 cm
# from the recorded path against amp-fr's 18, and mostly early in the raise (9.6 cm in its first third against
# 4.6), while near the apex it is as close as amp-fr (7.9 against 7.4 cm): AMP judges frames, not the path
# to a target (docs/design.md D29). Everything else is context-timed's:
# context-timed: context-precise plus a task onset (sim.task_onset_s 0.5) and the aim
# observation (sim.observe_aim). Why the onset: context raised its arm in 0.15 s, overshot and settled, with a
# reward-curve jerk of 102.6 against the recordings' 30.6 and its style distance 3.1 cm above amp-fr's; paid
# from the first step, arriving early was worth more than moving like the recordings. 0.5 s is under the
# earliest recorded forearm-rule peak of the held-out splits (0.53 s). Why the aim observation: it gave
# anywhere 0.03-0.05 r_max at equal samples, and context's front r_max is 0.024 under amp-fr's (docs/design.md
# D25, D26). Everything else is context-precise's:
# context-precise: context-plain plus the precision term on the facing bayes observer's reading ray (sim.w_precision
# 0.25 at sd 10 deg). Why: context plateaued with its reading 11.3 deg off (median), where legibility at
# sd 3 deg is flat once the nearest distractor is far and the paper's reward pays 0.0055 per degree; the
# Gaussian term on the very ray the observer reads pays 0.03-0.06 per degree from 3 to 20 deg off
# (docs/design.md D25). Everything else is context-plain's:
# context-plain: the first context-aware AMP policy. AMP-fr's style prior and pointing task (forearm rule, as amp-fr,
# so that its r_max compares like for like) on the amp_fr clips, with K = 4 distractors per episode around the
# target and a legibility reward: the bayes observer's posterior of the target among target + distractors,
# read from the "facing" viewpoint (deixis.observer). The task half of the reward (0.5) is split evenly between
# pointing accuracy (w_task) and legibility (w_legibility).
# Targets: the referential evaluation reads every policy from rest at the held-out targets and at targets drawn
# from the front region, with the hand on the target's side. So half the episodes take their clip's own target
# (jittered in a 0.2 m cube, Deichler 2023's value) and half a target drawn over the front region (azimuth
# +-70 deg, 0.6-3 m away, 0.5-2.2 m high: it covers SimConfig().target_region), and half the episodes start at
# rest (rsi_probability 0.5, as anywhere: with amp-fr's 0.9 only 10% of episodes practise the start that the
# evaluation uses).
# Distractors at 5, 10, 20 or 40 degrees from the target as seen from the eye at reset, one separation per
# episode: small separations are where aiming the gesture well matters.
name: context
description: context-timed plus the tracking term on its clip's own targets (w_tracking 0.25)
data:
  source: dataset
  selection: amp_fr
sim:
  mode: amp
  nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  w_imitation: 0.5
  w_task: 0.25
  w_legibility: 0.25
  w_tracking: 0.25
  w_precision: 0.25
  precision_sd_deg: 10.0
  precision_ray: observer
  rsi_probability: 0.5
  target_source: space
  clip_target_fraction: 0.5
  target_azimuth_deg: [-70, 70]
  target_distance: [0.6, 3.0]
  target_height: [0.5, 2.2]
  target_jitter: 0.2
  hand: side
  cross_hand_fraction: 0.2
  amp_frames: 2
  amp_episode_seconds: 2.0  # raise, then keep pointing: the references end at the apex, the task goes on
  context_objects: 4
  context_mode: separation
  context_separation_deg: [5, 10, 20, 40]
  context_viewpoint: facing
  task_onset_s: 0.5
  observe_aim: true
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
  total_samples: 4_000_000
  checkpoint_every: 10
  eval_every: 50  # deterministic evaluation, logged (every 200k samples)
  seed: 0
  update_threads: 1  # one thread everywhere: the same weights on any machine
