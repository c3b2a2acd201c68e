# The tune of `make tune-study` for the robot with 10 ms of delay (docs/results/tuning.md): the fixed-gain controller on the design set of
# config/benchmark/ under the disturbances of the robustness sweep (torques and sensors, not the robot:
# the robot tuned for is the command line's --set). Format and guard rails: docs/guide/tuning.md.
title: Kanayama gains and K_P on the benchmark's design set, one period of measurement delay
controller: fixed
parameters:
  controller.gains.k_x: {low: 0.2, high: 10.0, log: true}       # K_x [1/s]
  controller.gains.k_y: {low: 2.0, high: 400.0, log: true}      # K_y [1/m^2]
  controller.gains.k_theta: {damping: [1.0, 2.0]}               # K_theta = 2 zeta sqrt(K_y) <= 80, the adaptive k_max
  controller.wheel_pd.kp: {low: 0.5, high: 2.8, log: true}      # K_P [N m s/rad]: the margin under 10 ms caps it near 2.9
guards: {min_damping: 1.0, wheel_margin: 1.5}
runs:
  sweep: ../sweeps/robustness.yaml
  categories: [torque_step, torque_noise, sensor_noise]
  samples: 2
  seed: 30
objective: {mode: iae, min_success: 0.8, max_saturation: 0.05}
start:
  paper: {controller.gains.k_x: 1.0, controller.gains.k_y: 55.0, controller.gains.k_theta: 15.0, controller.wheel_pd.kp: 2.5}
  detuned: {controller.gains.k_x: 1.0, controller.gains.k_y: 5.0, controller.gains.k_theta: 4.48, controller.wheel_pd.kp: 2.5}
