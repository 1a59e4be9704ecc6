# Why: a coarser physics step at the same 30 Hz control, for speed (docs/design.md D23).
base: amp-fr
description: amp-fr on a coarser physics step (1/150 s x 5) with half the PD damping outside the torque limits
sim:
  physics:
    timestep: 0.006666666666666667
    substeps: 5
    pd_unclamped_damping: 0.5
