# Why: the default's style distance from the onsets on test_sphere is its pose, mostly its trunk turning 12 degrees less toward the target than the references (docs/design.md D64); neither its task nor AMP's discriminator, which sees a pose without its target, asks for that turn, and a tracking term added in a calm stage did not move it (D61). This run pays DeepMimic's tracking of the clip's own movement (w_tracking 0.25, in the episodes at their clip's own target, as context's recipe does: D29) from the first sample, and folds the default's later stages into one run from scratch: targets uniform in elevation (D40) and the left hand learnt mirrored (D58). Its best val_sphere check starts anywhere-sphere-track-scratch-calm (docs/design.md D65).
base: anywhere-sphere
description: anywhere-sphere from scratch with the tracking term, targets uniform in elevation and the left hand learnt mirrored, its best check chosen on val_sphere
sim:
  goal:
    target_elevation_deg: [-75.0, 75.0]
  reward:
    w_tracking: 0.25
train:
  mirror_hand: left
  total_samples: 5_000_000
  eval_split: val_sphere
