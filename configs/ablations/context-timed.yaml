# context without the tracking term (bundled as context until D29).
base: context
description: context-precise plus a task onset of 0.5 s and the aim observation
sim:
  reward:
    w_tracking: 0.0
