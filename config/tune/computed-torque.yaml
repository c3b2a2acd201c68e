# Tuning file for the model-based computed-torque controller: the Kanayama gains and the decay rates K4
# of its velocity loop. Format and guard rails: docs/guide/tuning.md.
title: Kanayama gains and K4 (computed-torque)
controller: computed-torque
parameters:
  controller.gains.k_x: {low: 0.2, high: 10.0, log: true}
  controller.gains.k_y: {low: 2.0, high: 400.0, log: true}
  controller.gains.k_theta: {damping: [1.0, 3.0]}
  controller.computed_torque.k4_v: {low: 2.0, high: 80.0, log: true}
  controller.computed_torque.k4_omega: {low: 2.0, high: 80.0, log: true}
runs:
  sweep: ../sweeps/robustness.yaml
  categories: [initial_pose, mass, friction, load_torque, torque_noise, sensor_noise, delay]
  samples: 2
  seed: 30
objective: {mode: pareto, weights: [1.0, 0.2]}   # IAE against effort: the front, and its knee by these weights
start:
  default: {controller.gains.k_x: 1.0, controller.gains.k_y: 55.0, controller.gains.k_theta: 15.0,
            controller.computed_torque.k4_v: 30.0, controller.computed_torque.k4_omega: 30.0}
