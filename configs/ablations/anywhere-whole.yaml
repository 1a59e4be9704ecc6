# Round three's candidate default: whole gestures on the sphere references, the withdrawal cue, task paid from 0.8 s (docs/design.md D31).
base: anywhere
description: anywhere on the sphere dataset, whole gestures (raise, hold, retraction on the target's withdrawal), task paid from 0.8 s
data:
  dataset: synthetic:sphere
  selection: whole
sim:
  episode:
    withdraw_fraction: 0.5
    withdraw_after_s: [1.8, 3.2]
  reward:
    task_onset_s: 0.8
  observation:
    observe_withdrawal: true
  amp:
    amp_episode_seconds: 4.5
