# The bundled anywhere without the aim observation (docs/design.md D25).
base: anywhere
description: anywhere-eye plus a sharp precision term on the eye-fingertip ray (w_precision 0.3, sd 10 deg)
sim:
  observation:
    observe_aim: false
