# Point so that an observer picks the target among distractors (docs/design.md D21, D25, D26, D29).
base: amp-fr
description: context-timed plus the tracking term on its clip's own targets (w_tracking 0.25)
sim:
  episode:
    rsi_probability: 0.5
  reward:
    w_task: 0.25
    w_precision: 0.25
    precision_ray: observer
    task_onset_s: 0.5
    w_tracking: 0.25
    w_legibility: 0.25
  goal:
    target_source: space
    target_azimuth_deg: [-70.0, 70.0]
    target_distance: [0.6, 3.0]
    target_height: [0.5, 2.2]
    target_jitter: 0.2
    hand: side
  context:
    context_objects: 4
  observation:
    observe_aim: true
train:
  total_samples: 4_000_000
  update_threads: 1
