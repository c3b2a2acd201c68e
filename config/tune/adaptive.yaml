# Tuning file for the adaptive controllers (adaptive-exact; --controller adaptive-nn with the
# controller.adaptive_nn.* rates): the initial gains and the gain tuner's own rates.
# Format and guard rails: docs/guide/tuning.md.
title: Initial gains and learning rates (adaptive-exact)
controller: adaptive-exact
parameters:
  controller.gains.k_x: {low: 0.2, high: 10.0, log: true}
  controller.gains.k_y: {low: 2.0, high: 400.0, log: true}
  controller.gains.k_theta: {damping: [1.0, 2.0]}               # <= 80 (controller.adaptive.k_max.k_theta)
  controller.adaptive.learning_rate.k_y: {low: 1.0, high: 5000.0, log: true}
  controller.adaptive.learning_rate.k_theta: {low: 0.1, high: 500.0, log: true}
runs:
  sweep: ../sweeps/robustness.yaml
  categories: [initial_pose, mass, friction, load_torque, torque_noise, sensor_noise]
  samples: 2
  seed: 30
objective: {mode: iae, min_success: 0.8, max_saturation: 0.05}
start:
  paper: {controller.gains.k_x: 1.0, controller.gains.k_y: 55.0, controller.gains.k_theta: 15.0,
          controller.adaptive.learning_rate.k_y: 200.0, controller.adaptive.learning_rate.k_theta: 20.0}
