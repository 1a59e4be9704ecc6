# Why: the aim observation made anywhere learn the last degrees faster (docs/design.md D25).
base: amp-fr-precise.yaml
description: amp-fr-precise plus the aim observation (the forearm ray and the direction to the target)
sim:
  observation:
    observe_aim: true
