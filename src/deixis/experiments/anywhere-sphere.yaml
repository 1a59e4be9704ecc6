# Up and down: anywhere with the sphere dataset's references (raising phases, every elevation); nothing else changed (docs/design.md D31).
# The bundled anywhere-sphere is this run's best check continued by configs/ablations/anywhere-sphere-elevation.yaml (targets drawn uniform in elevation, D40), then at action std 0.02 by anywhere-sphere-calm.yaml and anywhere-sphere-calm-more.yaml (D49, D55, D56).
base: anywhere
description: anywhere trained on the sphere dataset's raises (elevations -75..+75 deg), the recipe otherwise anywhere's
data:
  dataset: synthetic:sphere
  selection: anywhere_sphere
