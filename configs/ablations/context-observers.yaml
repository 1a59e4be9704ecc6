# Why: the facing observer's eye weight 0.5 is a placeholder (docs/design.md 8.1, D29).
base: context
description: context-track with legibility and precision paid over the facing observer's eye weights 0.25, 0.5 and 0.75
sim:
  context:
    observer_eye_weights: [0.25, 0.5, 0.75]
