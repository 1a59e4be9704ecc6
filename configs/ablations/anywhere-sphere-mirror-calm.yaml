# Why: the bundled anywhere-sphere points within 2.6 degrees (p90) in every band with its right hand and misses by up to 23 degrees with its left; run with its left hand mirrored from its right it meets the issue's bands everywhere (docs/design.md D57). This stage trains it so: every left-hand episode is seen, acted on and learnt as the mirror image of a right-hand one (train.mirror_hand), so the one skill that both hands use gets both hands' episodes, at the calm stages' noise and step (D49-D51). It changes only that (docs/design.md D58).
base: anywhere-sphere-calm.yaml
description: the bundled anywhere-sphere continued at action std 0.02 with its left-hand episodes learnt as mirrored right-hand ones
train:
  init_policy: runs/anywhere-sphere-calm-more/policy_best.pt  # the bundled anywhere-sphere's weights (deixis train configs/ablations/anywhere-sphere-calm-more.yaml --out runs/anywhere-sphere-calm-more)
  mirror_hand: left
