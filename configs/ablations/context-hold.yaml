# Why: context-timed fell past its 2 s episodes, and its front r_max trailed amp-fr's (docs/design.md D27).
base: context-timed.yaml
description: context-timed with 3 s episodes and more weight on the paper's pointing reward (w_task 0.35, w_legibility 0.15)
sim:
  reward:
    w_task: 0.35
    w_legibility: 0.15
  amp:
    amp_episode_seconds: 3.0
