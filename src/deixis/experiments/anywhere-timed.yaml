# anywhere-timed: anywhere-aim plus a task onset (sim.task_onset_s 0.7): the pointing and
# precision rewards pay only from 0.7 s after the movement toward the target began. Why: anywhere raised its arm
# to the target in 0.25-0.3 s from rest, the recordings in 0.6-1.0 s, and its reward curve's jerk was twice
# theirs (33.0 against 16.7 on the front test split, eye-fingertip rule); paid from the first step, with gamma
# 0.95, arriving early was worth more than moving like the recordings. 0.7 s is under the earliest recorded
# eye-fingertip peak of the held-out splits (0.87 s), so the evaluation's horizon still holds the apex
# (docs/design.md D26). Everything else is anywhere-aim's:
# anywhere-aim: anywhere-precise plus the aim observation (sim.observe_aim: the eye-fingertip ray's unit
# direction and the fingertip -> target direction, in the heading frame). Why: anywhere-precise still missed
# by 9 deg median on val360 after 2 M samples; the policy had to work the angle it is paid for out of body
# positions, to the degree (docs/design.md D25). Everything else is anywhere-precise's:
# anywhere-precise: anywhere-eye plus the precision term (sim.w_precision 0.3 at sd 10 deg on the eye-fingertip
# ray). Why: anywhere-eye plateaued at 17 deg median on test360 after 2 M samples, where the paper's pointing
# reward pays only 0.0055 per degree; the Gaussian term pays 0.03-0.06 per degree from 3 to 20 deg off
# (docs/design.md D25). Everything else is anywhere-eye's:
# anywhere-eye: point anywhere around the character, with the eye-fingertip rule (how people aim: the fingertip on the eye-target line).
# AMP style on every training movement (front and back targets) cut to the raising phase, and the pointing task
# reward (0.5 / 0.5, as amp-fr). Targets (deixis.sim.goals): half the episodes take their clip's recorded target
# (jittered in a 0.2 m cube), the others one drawn anywhere: azimuth -180..180 degrees, horizontal distance
# 0.4-6 m (log-uniform), height 0-3 m. The hand is the clip's for its own target, otherwise the one on the target's
# side, with 20% across the body as in the recordings. The periodic check looks at val360 (front and back).
# anywhere-eye and anywhere-forearm differ only in sim.pointing_rule; README "Point anywhere" compares them.
name: anywhere-timed
description: anywhere-aim plus a task onset of 0.7 s (no task reward before a person would reach the apex)
data:
  source: dataset
  selection: anywhere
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
  task_onset_s: 0.7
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
  amp_episode_seconds: 2.0  # raise (1.1-1.4 s in the recordings, back targets included), then keep pointing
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
