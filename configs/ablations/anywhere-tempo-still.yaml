# Why: paid for being on target within 5 degrees and still within 0.05 m/s after the asked rise, anywhere-tempo-hold-strong landed sooner (3.6 degrees off at the asked rise, its best check) but kept correcting through the hold, and each correction of 1.8 cm or more is rise to the segmenter (rise 2.55 s, D42). Here the hold is paid for stillness first: the on-target kernel widened to 10 degrees (the precision term's own) and the stillness kernel narrowed to 0.02 m/s, so that a correction costs more than the degrees it wins. Started from that best check, so only the hold changes (docs/design.md D46).
base: anywhere-tempo-hold-strong.yaml
description: anywhere-tempo-hold-strong with the hold paid for stillness (0.02 m/s) more than for the last degrees (10 degrees), started from its best check
sim:
  reward:
    hold_sd_deg: 10.0
    hold_speed_sd: 0.02
train:
  init_policy: runs/anywhere-tempo-hold-strong/policy_best.pt  # deixis train configs/ablations/anywhere-tempo-hold-strong.yaml --out runs/anywhere-tempo-hold-strong
  total_samples: 1_500_000
  critic_warmup_iterations: 30
