# Up and down: anywhere with the sphere dataset's references (raising phases, every elevation); nothing else changed (docs/design.md D31).
base: anywhere
description: anywhere trained on the sphere dataset's raises (elevations -75..+75 deg), the recipe otherwise anywhere's
data:
  dataset: synthetic:sphere
  selection: anywhere_sphere
