# The paper's rectangle (docs/theory.md section 4): corners
# (0,0) -> (4,0) -> (4,3) -> (0,3) -> (0,0) at 0.5 m/s, the heading jumping at
# each corner; 14 m of perimeter take 28 s. The robot starts 1 m inside.
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: rectangular
duration: 28.0                    # [s]
initial_pose: [0.0, 1.0, 0.0]     # [x m, y m, theta rad]
initial_velocity: [0.0, 0.0]      # [v m/s, omega rad/s]

trajectory:
  type: rectangular
  corners: [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]   # [[x m, y m], ...], visited in order
  closed: true                    # back to the first corner
  speed: 0.5                      # [m/s] along every side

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
    k_y: 65.0                     # K_y [1/m^2]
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
