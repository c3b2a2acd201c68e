# Clearpath Jackal: a four-wheel skid-steer base (one motor per side drives both its wheels).
# The planar model has two wheels: each stands for one side's pair, on an EFFECTIVE track
# (the skid-steer's kinematic track, wider than the wheels' own: ROS's diff_drive_controller
# multiplies the separation by 1.5 for it), and the front axle's support is the model's caster.
# The paper's circle scaled to its speed (1.0 m/s, half its 2.0 m/s top speed);
# config/robots/clearpath_jackal/ holds all four paper scenarios scaled the same way
# (generated from this file by tools/robots-table.py generate).
#
# Sources (cited beside each number):
#   [urdf]    jackal/jackal jackal_description/urdf/jackal.urdf.xacro (commit c6ab6ca)
#   [control] jackal/jackal jackal_control/config/control.yaml (jackal_velocity_controller)
# "estimate" marks a number no source gives; its comment says how it was made.
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: clearpath_jackal
duration: 40.0                    # [s], the paper's circle
initial_pose: [0.0, 0.0, 0.0]
trajectory:
  type: circular
  centre: [0.0, 0.0]
  radius: 3.0                     # [m]: the paper's 1.5 m x 2 (speed 1.0 / 0.5)
  speed: 1.0                      # [m/s]: half the 2.0 m/s limit of [control]
  start_angle: -1.5707963267948966  # [rad], the paper's circle's start point (below the centre)
  direction: 1                    # counter-clockwise, as the paper's circle
robot:
  chassis_mass: 16.523            # [kg] [urdf] chassis_link mass (with the four wheels 18.43 kg)
  chassis_inertia: 0.39719758     # [kg m^2] estimate: chosen so that the model's yaw inertia about the axle midpoint
                                  # (I_c + m_c d^2 + 2 m_w L^2 + 2 I_m, docs/theory.md) equals the URDF's, 0.55618:
                                  # chassis izz 0.4485 [urdf] + m_c (0.012^2 + 0.002^2) + 4 x (wheel izz 0.0013 +
                                  # 0.477 x (0.131^2 + 0.187795^2)), the wheels at wheelbase/2 = 0.131, track/2 = 0.187795
  wheel_mass: 0.954               # [kg] [urdf] 2 x 0.477: one side's two wheels
  wheel_spin_inertia: 0.0048      # [kg m^2] [urdf] 2 x wheel iyy 0.0024 (the joint axis is y)
  wheel_diameter_inertia: 0.0026  # [kg m^2] [urdf] 2 x wheel ixx 0.0013
  wheel_radius: 0.098             # [m] [urdf] wheel_radius
  half_track: 0.2816925           # [m] effective track / 2: [urdf] track 0.37559 x [control] wheel_separation_multiplier
                                  # 1.5 / 2 (skid-steer: the track that makes omega = (v_r - v_l) / (2 L) hold)
  com_offset: 0.012               # [m] [urdf] chassis_link inertial origin x = 0.012 (y = 0.002 not modelled)
  com_height: 0.0325              # [m] [urdf] inertial z 0.067 less wheel_vertical_offset 0.0345
  caster_offset: 0.131            # [m] estimate: the front axle (wheelbase / 2 = 0.262 / 2 [urdf]) as the caster
  friction_coefficient: 0.5       # [-] [urdf] the wheels' gazebo mu1 = mu2 = 0.5
simulation: {control_period: 0.01, substeps: 10}
controller:
  type: fixed
  gains:                          # the paper's circle gains scaled with the path (k_y / 2^2, k_theta / 2)
    k_x: 1.0
    k_y: 13.75                    # [1/m^2] 55 / 4
    k_theta: 7.5                  # [1/m] 15 / 2
  limits:
    v_max: 2.0                    # [m/s] [control] linear.x.max_velocity
    omega_max: 4.0                # [rad/s] [control] angular.z.max_velocity
    accel_max: 4.0                # [m/s^2] estimate: [control] allows 20, beyond the traction mu g = 4.9 m/s^2
    alpha_max: 25.0               # [rad/s^2] [control] angular.z.max_acceleration
    physical: true                # estimate: clip the summed torque to keep the caster (the front axle's
                                  # stand-in) on the floor: without it the wheels' 2 x 4.4 N m lift the
                                  # chassis 28 deg off it in MuJoCo (m g d = 1.9 N m holds it down)
  wheel_pd:                       # the paper's wheel loop bandwidth kept (kp / J = 73.6 1/s, kd / J = 0.294) with
    kp: 4.85                      # J = m R^2 / 4 + I R^2 / (4 L^2) + I_w = 0.0659 kg m^2; estimate
    kd: 0.0194                    # [N m s^2/rad] kd / J = 0.294 1/s, as kp above
    derivative_filter: 0.02       # [s] the paper's T_f (config/scenarios/circular.yaml)
    torque_max: 4.4               # [N m] per side, estimate: the traction limit mu (m g / 2) R = 0.5 x 90.4 N x 0.098 m
    curvature_keeping: true
plant:
  actuator:                       # no motor data published with the description: both estimates
    stall_torque: 8.8             # [N m] estimate: twice the traction-limited torque, so the motor limits only near top speed
    no_load_speed: 25.5           # [rad/s] estimate: 1.25 x the wheel speed of the 2.0 m/s limit (20.4 rad/s)
mujoco:
  floor_friction: 0.5             # [-] [urdf] gazebo mu 0.5, as robot.friction_coefficient
