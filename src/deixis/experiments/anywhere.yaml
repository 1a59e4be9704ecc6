# Point anywhere: amp-fr's style prior on every raise, targets all around, eye-fingertip rule (docs/design.md D18, D25).
base: amp-fr
description: point anywhere around the character; the bundled policy (anywhere-precise plus the aim observation)
data:
  selection: anywhere
sim:
  episode:
    rsi_probability: 0.5
  reward:
    pointing_rule: eye_fingertip
    w_precision: 0.3
  goal:
    target_source: space
    target_jitter: 0.2
    hand: side
  observation:
    observe_aim: true
train:
  total_samples: 6_000_000
  update_threads: 1
  eval_split: val360
