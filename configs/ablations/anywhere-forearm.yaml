# The paper's forearm rule against anywhere-eye's eye-fingertip rule (docs/design.md D18).
base: anywhere-eye.yaml
description: AMP on all training movements (raising phase), targets anywhere around the character, forearm rule
sim:
  reward:
    pointing_rule: forearm
