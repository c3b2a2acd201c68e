# A straight line at 0.5 rad, three 1.5 m legs at 0.4 m/s and 0.3 m/s^2, 1.5 s stops between.
# family: stop
# held_out: true
# Written by tools/make-benchmark-paths.py; keys: config/README.md.
name: stop_and_go_slow
duration: 20.8                    # [s]
initial_pose: [-0.1438, 0.2633, 0.2000]  # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]

trajectory:
  type: waypoints
  csv: stop_and_go_slow.csv                  # [t s, x m, y m] every 0.2 s
  interpolation: linear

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
