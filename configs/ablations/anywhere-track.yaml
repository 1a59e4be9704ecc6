# Why: the most precise policies leave the recorded wrist path early in the raise (docs/design.md D29).
base: anywhere
description: anywhere-aim plus the tracking term on its clip's own targets (w_tracking 0.25)
sim:
  reward:
    w_tracking: 0.25
