# Why: trained on one observer (the facing bayes at eye weight 0.5), context is read right there and wrong by the others (issue 30); the mean over eye weights moved the best-read weight instead of flattening the curve (docs/design.md D29). Paying the worst reading pays only a gesture whose arm and eye lines both pass through the target, which is what every observer reads (D35, D37). Started from the bundled context, which already points among distractors.
base: context
description: context with legibility and precision paid for the worst of the facing observer's readings at eye weights 0, 0.25, 0.5, 0.75 and 1 (the arm line to the eye line), started from the bundled context
sim:
  context:
    observer_eye_weights: [0.0, 0.25, 0.5, 0.75, 1.0]
    observer_combine: min
train:
  init_normalizer: continue  # as it ran: the warm start's observation statistics went on updating (D50)
  init_policy: context
