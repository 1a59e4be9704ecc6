# Why: anywhere-sphere's worst regions are the ones its training rarely asked for: heights uniform in 0-3 m put 9 % of its drawn targets above +50 degrees from the eye and 2 % above +65, where val_sphere gives that band a fifth of its regions. Drawn uniform in elevation (-75..+75, the references' span), every band is asked for alike; the run started from the bundled anywhere-sphere of its day (sha256 3d9f4e16..., in git before this file's bundling commit; `deixis train anywhere-sphere` makes its like), so only the targets change. Its best check is the bundled anywhere-sphere now, so init_policy names the first stage's run folder (docs/design.md D40).
base: anywhere-sphere
description: anywhere-sphere continued on targets drawn uniform in elevation from the eye (-75 to +75 degrees), its best check chosen on val_sphere
sim:
  goal:
    target_elevation_deg: [-75.0, 75.0]
train:
  init_normalizer: continue  # as it ran: the warm start's observation statistics went on updating (D50)
  init_policy: runs/anywhere-sphere/policy_best.pt  # deixis train anywhere-sphere --out runs/anywhere-sphere
  total_samples: 3_000_000
  eval_split: val_sphere
