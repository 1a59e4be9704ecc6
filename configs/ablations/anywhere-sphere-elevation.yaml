# Why: anywhere-sphere's worst regions are the ones its training rarely asked for: heights uniform in 0-3 m put 9 % of its drawn targets above +50 degrees from the eye and 2 % above +65, where val_sphere gives that band a fifth of its regions. Drawn uniform in elevation (-75..+75, the references' span), every band is asked for alike; the run starts from the bundled anywhere-sphere, so only the targets change (docs/design.md D40).
base: anywhere-sphere
description: anywhere-sphere continued on targets drawn uniform in elevation from the eye (-75 to +75 degrees), its best check chosen on val_sphere
sim:
  goal:
    target_elevation_deg: [-75.0, 75.0]
train:
  init_policy: anywhere-sphere
  total_samples: 3_000_000
  eval_split: val_sphere
