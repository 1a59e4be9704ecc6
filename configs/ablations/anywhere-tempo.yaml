# Why: the task paid from the first step made anywhere snap (rise 0.53 s, 2.93 m/s), an onset alone moved when the arm arrived but not how (D26), and a goal moved from outside was followed in catch-ups (D39). Here the policy is told the rise asked of it and a clock, and is paid through that rise for keeping its pointing angle on a minimum-jerk schedule from where it started to the target; the task pays from the rise on. Its two numbers read 3 times their value (the lesson of the withdrawal cue, D31). Started from the bundled anywhere, so only the tempo is learnt (docs/design.md D41).
base: anywhere
description: anywhere told a requested rise (0.5-1.5 s) and paid through it for a minimum-jerk approach of the pointing angle, started from the bundled anywhere
sim:
  reward:
    w_tempo: 0.5
    tempo_sd_deg: 15.0
  observation:
    observe_tempo: true
    tempo_scale: 3.0
train:
  init_normalizer: continue  # as it ran: the warm start's observation statistics went on updating (D50)
  init_policy: anywhere
  total_samples: 4_000_000
