# anywhere-sphere with the withdrawal cue and its rest reward, on its own raise references: which half of anywhere-whole-2s stops learning (docs/design.md D31).
base: anywhere-sphere
description: anywhere-sphere with the target withdrawn 0.8-1.4 s into half of the 2 s episodes (its references still the raises)
sim:
  episode:
    withdraw_fraction: 0.5
    withdraw_after_s: [0.8, 1.4]
  observation:
    observe_withdrawal: true
