# The first context policy: context-precise without the precision term (docs/design.md D21).
base: context-precise.yaml
description: AMP-fr with 4 distractors per episode, front targets from rest, and a legibility reward (bayes observer, facing)
sim:
  reward:
    w_precision: 0.0
    precision_ray: rule
