# Tuning file for regulated pure pursuit: its lookahead and the along-track gain.
# Format: docs/guide/tuning.md (no wheel loop: the guard rail is the positive ranges).
title: Lookahead and along-track gain (pure-pursuit)
controller: pure-pursuit
parameters:
  controller.pure_pursuit.lookahead_time: {low: 0.05, high: 1.5, log: true}
  controller.pure_pursuit.min_lookahead_distance: {low: 0.05, high: 0.5, log: true}
  controller.pure_pursuit.max_lookahead_distance: {low: 0.5, high: 2.0, log: true}
  controller.pure_pursuit.along_track_gain: {low: 0.1, high: 5.0, log: true}
runs:
  sweep: ../sweeps/robustness.yaml
  categories: [initial_pose, mass, friction, torque_noise, sensor_noise, dropout]
  samples: 2
  seed: 30
objective: {mode: iae, min_success: 0.7, max_saturation: 0.05}
start:
  default: {controller.pure_pursuit.lookahead_time: 0.3, controller.pure_pursuit.min_lookahead_distance: 0.1,
            controller.pure_pursuit.max_lookahead_distance: 0.5, controller.pure_pursuit.along_track_gain: 1.0}
