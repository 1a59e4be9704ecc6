# anywhere-withdraw-rest started from the bundled anywhere-sphere policy, which already points: a run from scratch that pays for the return to rest never learns to point (docs/design.md D31), so the pointing is inherited and only the retraction on the withdrawal cue is learnt.
base: anywhere-withdraw-rest.yaml
description: anywhere-withdraw-rest started from the bundled anywhere-sphere (its actor and observation statistics; the withdrawal cue at weight 0)
train:
  init_policy: anywhere-sphere
