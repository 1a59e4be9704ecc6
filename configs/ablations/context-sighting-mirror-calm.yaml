# Why: context-sighting-calm-more's right hand sights along its arm and its left hand does not; run with its left hand mirrored from its right it read 0.92 at worst at 10 degrees (from 0.71) with its cues 3.9 degrees apart (from 7.7), but 0.9425 at 40 degrees, 3 targets of 400 short of 0.95 (docs/design.md D59). This stage trains it so, as D58 did for the sphere: every left-hand episode is seen, acted on and learnt as the mirror image of a right-hand one (train.mirror_hand), at the calm stages' noise and step. It changes only that (docs/design.md D62).
base: context-sighting-calm-more.yaml
description: context-sighting-calm-more continued for 1.0 M samples at action std 0.02 with its left-hand episodes learnt as mirrored right-hand ones
train:
  init_policy: runs/context-sighting-calm-more/policy.pt  # D54's last policy (deixis train configs/ablations/context-sighting-calm-more.yaml --out runs/context-sighting-calm-more)
  mirror_hand: left
