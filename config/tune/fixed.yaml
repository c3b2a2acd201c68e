# Tuning file for the fixed-gain controller (Kanayama back-stepping + the PD wheel loop):
# python -m backstep tune config/scenarios/circular.yaml --space config/tune/fixed.yaml --trials 200 --out DIR
# Format and guard rails: docs/guide/tuning.md.
title: Kanayama gains and the wheel loop's K_P (fixed)
controller: fixed
parameters:
  controller.gains.k_x: {low: 0.2, high: 10.0, log: true}       # K_x [1/s]
  controller.gains.k_y: {low: 2.0, high: 400.0, log: true}      # K_y [1/m^2]
  controller.gains.k_theta: {damping: [1.0, 3.0]}               # K_theta = 2 zeta sqrt(K_y) [1/m]
  controller.wheel_pd.kp: {low: 1.0, high: 6.0, log: true}      # K_P [N m s/rad] (the margin caps it near 6)
guards:
  min_damping: 1.0               # zeta_min, as the adaptive tuner's projection
  wheel_margin: 1.5              # gain margin of the wheel loop under the scenarios' delay
runs:
  sweep: ../sweeps/robustness.yaml
  categories: [initial_pose, mass, inertia, wheel_radius, half_track, com_offset, friction, load_torque,
               torque_step, torque_ripple, torque_noise, sensor_noise, dropout]
  samples: 3                     # draws per grid point (the sweep has 42 a category and 4 a start-pose grid point)
  seed: 30
objective:
  mode: iae                      # mean position IAE ...
  min_success: 0.8               # ... with a robustness score (mean category success rate) of at least this
  max_saturation: 0.05           # ... and a mean saturated fraction of at most this
start:                           # run first
  paper: {controller.gains.k_x: 1.0, controller.gains.k_y: 55.0, controller.gains.k_theta: 15.0, controller.wheel_pd.kp: 5.0}
  detuned: {controller.gains.k_x: 1.0, controller.gains.k_y: 5.0, controller.gains.k_theta: 4.48, controller.wheel_pd.kp: 5.0}
