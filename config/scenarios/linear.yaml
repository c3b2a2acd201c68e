# The paper's straight line (docs/theory.md section 4): from (0, 0)
# heading pi/4 at 0.5 m/s; the robot starts 1 m to the left of the start.
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: linear
duration: 20.0                    # [s]
initial_pose: [0.0, 1.0, 0.0]     # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]      # [v m/s, omega rad/s]

trajectory:
  type: linear
  start: [0.0, 0.0]               # [m, m]
  heading: 0.7853981633974483     # [rad], pi/4
  speed: 0.5                      # [m/s]

robot: ../robot.yaml              # the controller's nominal model (path relative to this file)

simulation:
  control_period: 0.01            # T [s]
  substeps: 10                    # RK4 steps of the plant per control period

# plant: omitted, so the simulated robot is the nominal one, without friction
# or disturbance.

controller:
  type: fixed                     # back-stepping with constant gains
  gains:
    k_x: 1.0                      # K_x [1/s]
    k_y: 55.0                     # K_y [1/m^2]
    k_theta: 15.0                 # K_theta [1/m]
  limits:
    v_max: 1.5                    # |v_c| [m/s]
    omega_max: 4.0                # |omega_c| [rad/s]
    accel_max: 5.0                # |dv_c/dt| [m/s^2]
    alpha_max: 30.0               # |domega_c/dt| [rad/s^2]
  wheel_pd:
    kp: 5.0                       # K_P [N m s/rad], both wheels
    kd: 0.02                      # K_D [N m s^2/rad], both wheels
    derivative_filter: 0.02       # T_f [s]
    torque_max: 10.0              # per-wheel |tau| limit [N m]
    curvature_keeping: true       # scale both torques together when one saturates
