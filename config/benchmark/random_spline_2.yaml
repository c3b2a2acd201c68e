# A smooth random spline (seed 2): 12 steps of a random walk, 0.3-0.8 m/s.
# family: random
# held_out: true
# Written by tools/make-benchmark-paths.py; keys: config/README.md.
name: random_spline_2
duration: 41.4                    # [s]
initial_pose: [-0.2372, 0.1836, 0.6121]  # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]

trajectory:
  type: waypoints
  csv: random_spline_2.csv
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
