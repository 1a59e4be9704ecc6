# context-aim without the aim observation (docs/design.md D25).
base: context-aim.yaml
description: context-plain plus a sharp precision term on the facing observer's reading ray (w_precision 0.25, sd 10 deg)
sim:
  observation:
    observe_aim: false
