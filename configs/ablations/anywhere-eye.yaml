# anywhere before the precision term (bundled as anywhere until D25).
base: anywhere-precise.yaml
description: AMP on all training movements (raising phase), targets anywhere around the character, eye_fingertip rule
sim:
  reward:
    w_precision: 0.0
