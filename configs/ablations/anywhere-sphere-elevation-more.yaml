# Why: the bundled anywhere-sphere is anywhere-sphere-elevation's best val_sphere check, at 1.64 M of that stage's 3.0 M samples, and that stage was still lowering its high bands (front above +50 degrees: 19.5 to 6.3 at the best check, 2.9 for the last policy) while its val360 quadrants moved both ways. This stage continues from the bundled file on the same targets, after 30 iterations that train only the fresh critic and discriminator (D44), to see whether the bands come down without the quadrants going up (docs/design.md D45).
base: anywhere-sphere-elevation.yaml
description: the bundled anywhere-sphere continued on targets uniform in elevation from the eye, after a critic warm-up, its best check chosen on val_sphere
train:
  init_policy: runs/anywhere-sphere-elevation/policy_best.pt  # the anywhere-sphere bundled in its day (deixis train configs/ablations/anywhere-sphere-elevation.yaml --out runs/anywhere-sphere-elevation)
  total_samples: 2_000_000
  critic_warmup_iterations: 30
