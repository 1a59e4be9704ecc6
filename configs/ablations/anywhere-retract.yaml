# anywhere-withdraw-rest started from the bundled anywhere-sphere policy, which already points: a run from scratch that pays for the return to rest never learns to point (docs/design.md D31), so the pointing is inherited and only the retraction on the withdrawal cue is learnt. Its style prior sees whole movements (raise, hold, retraction: a prior of raises alone never saw an arm come down), and the rest kernel is wide (rest_scale 3: 0.23 at 0.7 m from rest, 0.97 at 0.1 m), since from an arm raised 0.7 m the default 40 pays nothing (3e-9) and teaches nothing.
base: anywhere-withdraw-rest.yaml
description: anywhere-withdraw-rest on whole movements, started from the bundled anywhere-sphere (its actor and observation statistics; the withdrawal cue at weight 0), with a wide rest kernel
data:
  selection: whole
sim:
  reward:
    rest_scale: 3.0
train:
  init_normalizer: continue  # as it ran: the warm start's observation statistics went on updating (D50)
  init_policy: runs/anywhere-sphere/policy_best.pt  # the anywhere-sphere bundled in its day (sha256 3d9f4e16...; deixis train anywhere-sphere --out runs/anywhere-sphere)
