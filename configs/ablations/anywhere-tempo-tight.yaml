# Why: anywhere-tempo's best check, asked for 0.75 s, is still 5.3 degrees off (median, val360) when its schedule reaches the target and creeps the rest of the way (3.5 at 1.0 s, best 1.5), so the segmenter's rise reads 1.47 s against the recordings' 0.73: with sd 15 a landing 5 degrees off keeps 95 % of the tempo term. At sd 5 it keeps 61 %, so arriving on time is paid. Started from that check, so only the landing is learnt (docs/design.md D41).
base: anywhere-tempo.yaml
description: anywhere-tempo with the tempo term's sd at 5 degrees, started from anywhere-tempo's best val360 check
sim:
  reward:
    tempo_sd_deg: 5.0
train:
  init_policy: runs/anywhere-tempo/policy_best.pt  # deixis train configs/ablations/anywhere-tempo.yaml --out runs/anywhere-tempo
  total_samples: 1_600_000
