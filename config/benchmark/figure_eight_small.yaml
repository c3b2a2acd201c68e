# Gerono's lemniscate of half-width 1.0 m at 0.5 m/s, twice round.
# family: figure-eight
# held_out: true
# Written by tools/make-benchmark-paths.py; keys: config/README.md.
name: figure_eight_small
duration: 24.2                    # [s]
initial_pose: [-0.2119, 0.2124, 0.4841]  # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]

trajectory:
  type: waypoints
  csv: figure_eight_small.csv                  # [t s, x m, y m] every 0.2 s
  interpolation: cubic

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
