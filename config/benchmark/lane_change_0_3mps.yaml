# A 1 m lane change over about 3 m of travel at 0.3 m/s.
# family: s-curve
# held_out: false
# Written by tools/make-benchmark-paths.py; keys: config/README.md.
name: lane_change_0_3mps
duration: 33.4                    # [s]
initial_pose: [-0.0000, 0.3000, -0.2999]  # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]

trajectory:
  type: waypoints
  csv: lane_change_0_3mps.csv                  # [t s, x m, y m] every 0.2 s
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
