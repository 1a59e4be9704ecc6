# Why: with the cue at 1 once withdrawn, anywhere-retract's cue weights grew to about 0.02 in 0.35 M samples and moved the actions by 0.006 (a retraction needs about 0.1): the weights move at the optimiser's pace, so a cue 5 times larger moves the actions 5 times sooner (docs/design.md D31).
base: anywhere-retract.yaml
description: anywhere-retract with the withdrawal cue reading 5 once the target is withdrawn
sim:
  observation:
    withdrawn_cue: 5.0
