# anywhere-retract with the tracking term on its clips' own targets (as context's, D29): where an episode points at its reference's own target, the target is withdrawn when that person retracted and the reward follows the recorded retraction, a dense signal for what the withdrawal cue asks.
base: anywhere-retract.yaml
description: anywhere-retract plus DeepMimic's imitation reward (w_tracking 0.25) in episodes at their clip's own target
sim:
  reward:
    w_tracking: 0.25
