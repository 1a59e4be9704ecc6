# Why: D65's recipe (tracking from the first sample, targets uniform in elevation, the left hand learnt mirrored) left the default's style distance where it was (5.74 cm on val_sphere against 5.75): its trunk turns less toward the target than the references' and its elbow bends 12 degrees more, and AMP's discriminator, which sees a pose without its target, cannot charge either. Here the discriminator is told the target (sim.amp.condition_on_target: each frame carries the direction from the root to the episode's target, a reference clip's own target for its frames), so that it judges a pose for its target. It changes only that (docs/design.md D68).
base: anywhere-sphere-track-scratch.yaml
description: D65's first run with the discriminator told the target
sim:
  amp:
    condition_on_target: true
