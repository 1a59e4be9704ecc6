# Why: the paper's reward pays 0.0055 per degree near the target, this term 0.03-0.06 (docs/design.md D25).
base: amp-fr
description: amp-fr plus a sharp precision term on the forearm ray (w_precision 0.3, sd 10 deg)
sim:
  reward:
    w_precision: 0.3
