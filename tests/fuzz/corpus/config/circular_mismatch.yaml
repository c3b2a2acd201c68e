# The circle of circular.yaml with model uncertainty: the simulated robot is
# 30 % heavier and 30 % more inert than the controller's nominal model, has
# viscous wheel friction and a bounded torque disturbance on each wheel.
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: circular_mismatch
duration: 40.0                    # [s]
initial_pose: [0.0, 0.0, 0.0]     # [x m, y m, theta rad], at the centre
initial_velocity: [0.0, 0.0]      # [v m/s, omega rad/s]

trajectory:
  type: circular
  centre: [0.0, 0.0]              # [m, m]
  radius: 1.5                     # [m]
  speed: 0.5                      # [m/s]
  start_angle: -1.5707963267948966  # [rad], -pi/2: the start point is (0, -1.5)
  direction: 1                    # +1 counter-clockwise, -1 clockwise

robot: ../robot.yaml              # the controller's nominal model (path relative to this file)

simulation:
  control_period: 0.01            # T [s]
  substeps: 10                    # RK4 steps of the plant per control period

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

plant:                            # the simulated robot: the nominal robot, then ...
  mass_scale: 1.3                 # x chassis_mass and wheel_mass
  inertia_scale: 1.3              # x chassis_inertia, wheel_spin_inertia, wheel_diameter_inertia
  friction:
    viscous: 0.05                 # b_w [N m s/rad], on each wheel
  disturbance:                    # tau_d = bias + amplitude sin(2 pi f t + phase), per wheel [right, left]
    bias: [0.3, -0.2]             # [N m]
    amplitude: [0.5, 0.5]         # [N m]
    frequency: 0.5                # f [Hz]
    phase: [0.0, 1.57]            # [rad]
