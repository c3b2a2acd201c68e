# S-curves: y = 0.5 sin(1.0 t) at 1.0 m/s forward.
# family: s-curve
# held_out: false
# Written by tools/make-benchmark-paths.py; keys: config/README.md.
name: s_curve_1mps
duration: 20.0                    # [s]
initial_pose: [-0.1342, 0.2683, 0.1636]  # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]

trajectory:
  type: sinusoidal
  forward_speed: 1.0
  amplitude: 0.5
  angular_frequency: 1.0
  start: [0.0, 0.0]

robot: ../robot.yaml              # the controller's nominal model (path relative to this file)

simulation:
  control_period: 0.01            # T [s]
  substeps: 10                    # RK4 steps of the plant per control period

controller:
  type: fixed
  gains:
    k_x: 1.0                      # K_x [1/s]
    k_y: 55.0                     # K_y [1/m^2], the paper's
    k_theta: 15.0                 # K_theta [1/m]
