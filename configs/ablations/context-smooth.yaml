# Why: 2 frames show a speed; 4 at 30 Hz (0.1 s) a change of acceleration (docs/design.md D26).
base: context-hold.yaml
description: context-hold with a 4-frame discriminator (amp_frames 4)
sim:
  amp:
    amp_frames: 4
