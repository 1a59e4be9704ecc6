# Why: anywhere-tempo's best check lands a median 5.3 degrees off when its asked rise has passed and creeps the rest of the way; narrower tempo and precision kernels (anywhere-tempo-tight, -land) did not land it sooner (D41). The creep is motion after the rise, so this pays for its absence: from the asked rise on, w_hold x (on target, sd 5 degrees) x (the pointing wrist still, sd 0.05 m/s). A stroke that lands short and creeps earns less of it than one that arrives on time and stays. Started from that check, so only the landing and the hold are learnt (docs/design.md D42).
base: anywhere-tempo.yaml
description: anywhere-tempo paid w_hold 1.0 for being on target and still after the asked rise, started from anywhere-tempo's best val360 check
sim:
  reward:
    w_hold: 1.0
train:
  init_policy: runs/anywhere-tempo/policy_best.pt  # deixis train configs/ablations/anywhere-tempo.yaml --out runs/anywhere-tempo
  total_samples: 2_000_000
