# anywhere-sphere with whole gestures and the withdrawal cue in its 2 s episodes: anywhere-whole without its 4.5 s episodes and late task (docs/design.md D31).
base: anywhere-sphere
description: anywhere-sphere on whole gestures (raise, hold, retraction), the target withdrawn 0.8-1.4 s into half of the 2 s episodes
data:
  selection: whole
sim:
  episode:
    withdraw_fraction: 0.5
    withdraw_after_s: [0.8, 1.4]
  observation:
    observe_withdrawal: true
