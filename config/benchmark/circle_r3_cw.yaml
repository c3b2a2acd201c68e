# A circle of radius 3.0 m, clockwise, at 0.5 m/s.
# family: circle
# held_out: false
# Written by tools/make-benchmark-paths.py; keys: config/README.md.
name: circle_r3_cw
duration: 40.0                    # [s]
initial_pose: [0.0000, -3.3000, -3.4416]  # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]

trajectory:
  type: circular
  centre: [0.0, 0.0]
  radius: 3.0
  speed: 0.5
  start_angle: -1.5707963267948966
  direction: -1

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
