# Why: every warm start so far lost what it started from in its first checks (anywhere-tempo-hold-strong: 5.3 degrees off at the asked rise to start with, 8.7 after 0.2 M samples), because its critic and discriminator start fresh and the first advantages, from a random value, move the trained actor. Here the first 30 iterations (123 k samples) train only the critic and the discriminator, the actor held, and then the hold-strong stage runs as before (docs/design.md D44).
base: anywhere-tempo-hold-strong.yaml
description: anywhere-tempo-hold-strong after 30 iterations that train only its critic and discriminator, started from anywhere-tempo's best val360 check
train:
  critic_warmup_iterations: 30
