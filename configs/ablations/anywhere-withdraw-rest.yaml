# anywhere-withdraw with the rest term weighted below what pointing pays (0.3 against w_task + w_precision = 0.8): does the rest reward's size stop the learning (docs/design.md D31)?
base: anywhere-withdraw.yaml
description: anywhere-withdraw with the return to rest paid 0.3 per step at most, below a perfect point's 0.62
sim:
  reward:
    w_rest: 0.3
