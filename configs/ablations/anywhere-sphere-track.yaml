# Why: the default points within 3.1 degrees (p90) in every band but its style distance from the onsets on test_sphere's recorded movements is 6.9 cm against the issue's 6. AMP's discriminator judges whether frames look recorded, not whether the path to this target is the recorded one; DeepMimic's tracking of the clip's own movement (sim.reward.w_tracking, paid in the episodes that point at their clip's own target) brought context's style down (design D29). This stage continues the default so, changing only that (docs/design.md D61).
base: anywhere-sphere-mirror-calm.yaml
description: the default anywhere-sphere continued at action std 0.02, mirrored, with the tracking of the clips' own movements paid
sim:
  reward:
    w_tracking: 0.25
train:
  init_policy: runs/anywhere-sphere-mirror-calm/policy_best.pt  # the bundled default (deixis train configs/ablations/anywhere-sphere-mirror-calm.yaml --out runs/anywhere-sphere-mirror-calm)
