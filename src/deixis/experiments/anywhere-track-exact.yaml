# anywhere-track-exact: anywhere-track with the clips' own targets used exactly (sim.target_jitter 0, was 0.2).
# Why: anywhere-track pays DeepMimic's imitation reward for the recorded path to the clip's target, while the
# task pays for a target jittered in a 0.2 m cube around it (typically 2-3 deg away, up to 7 at 1.5 m): on half of the
# episodes the two rewards asked for different apexes, and anywhere-track lost precision (val360 median 3.8
# against anywhere's 2.2 deg). The space half of the targets is drawn as before. Everything else is anywhere-track's:
# anywhere-track: anywhere-aim (bundled as anywhere) plus the tracking term (sim.w_tracking 0.25): in episodes
# that point at their clip's own target, DeepMimic's imitation reward against the clip, beside the style reward.
# Why: anywhere's style distance on test360 is over issue 14's 8 cm in 4 of 8 quadrants; the policies that
# point most precisely leave the recorded path of the pointing wrist early in the raise while ending near the
# recorded apex (docs/design.md D29). Everything else is anywhere-aim's:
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
name: anywhere-track-exact
description: anywhere-track with its clips' own targets unjittered (target_jitter 0)
data:
  source: dataset
  selection: anywhere
sim:
  mode: amp
  nthread: 0  # MuJoCo batch threads: 0 = all CPUs
  w_imitation: 0.5
  w_task: 0.5
  pointing_rule: eye_fingertip
  w_tracking: 0.25
  w_precision: 0.3
  precision_sd_deg: 10.0
  precision_ray: rule
  observe_aim: true
  # Half the episodes start at a clip's first frame (at rest), not the 0.9 of amp-fr: with 0.9 only 3.5% of
  # episodes began at rest with a target behind, and after 2 M samples the policy pointed 70-87 deg off
  # behind, its pelvis never turning (evaluation starts every episode at rest).
  rsi_probability: 0.5
  target_source: space
  clip_target_fraction: 0.5
  target_azimuth_deg: [-180, 180]
  target_distance: [0.4, 6.0]
  target_height: [0.0, 3.0]
  target_jitter: 0.0  # the tracked path ends at the target it is paid to point at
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
