# Why: anywhere-tempo's best check lands a median 5.3 degrees off when its asked rise has passed and creeps the rest of the way (D41); the task's terms pay from that moment on, and at precision_sd_deg 10 a point 5 degrees off keeps 88 % of the precision term, so the creep costs little. At 4 degrees it keeps 46 %, so landing on target when the rise ends is paid, where narrowing the tempo term's kernel (anywhere-tempo-tight) only starved the stroke. Started from that check, so only the landing is learnt (docs/design.md D41).
base: anywhere-tempo.yaml
description: anywhere-tempo with the precision term's sd at 4 degrees, started from anywhere-tempo's best val360 check
sim:
  reward:
    precision_sd_deg: 4.0
train:
  init_policy: runs/anywhere-tempo/policy_best.pt  # deixis train configs/ablations/anywhere-tempo.yaml --out runs/anywhere-tempo
  total_samples: 1_200_000
