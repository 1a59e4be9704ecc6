# Why: anywhere-retract-cue5 learnt to lower its arm on the cue, but stopped 7-8 cm from rest (median closest approach on val360 at 1.6 M samples), where its wide rest kernel (rest_scale 3) pays 0.98 against 0.99 at 5 cm and so no longer pulls; the mean with the default narrow kernel (40: 0.77 at 8 cm, 0.90 at 5 cm) still pays an arm starting down from a point and also its last centimetres (docs/design.md D31).
base: anywhere-retract-cue5.yaml
description: anywhere-retract-cue5 with the rest term the mean of a wide (3) and a narrow (40) kernel
sim:
  reward:
    rest_fine_scale: 40.0
