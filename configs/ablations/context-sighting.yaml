# Why: paid the worst reading, context-worst moved its gesture between its arm line and its eye line rather than onto both (arm to eye 20.5 degrees at the apex), since no arm pose alone agrees them and the style prior held no posture that does (D35, D38). Its references are now the sighting distribution's: the paper's movements with the arm extended and the head leaning onto it (arm line to eye line 4.9 degrees at the apex, median), so the prior holds a gesture that every observer reads. Everything else is context-worst's, started from the bundled context, after 30 iterations that train only the fresh critic and discriminator (D44; docs/design.md D43).
base: context-worst.yaml
description: context-worst with its style references (and their raises) from the sighting distribution, started from the bundled context
data:
  dataset: synthetic:sighting
train:
  total_samples: 2_000_000
  critic_warmup_iterations: 30
