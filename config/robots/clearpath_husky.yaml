# Clearpath Husky: a four-wheel skid-steer base (one motor per side drives both its wheels).
# The planar model has two wheels: each stands for one side's pair, on an EFFECTIVE track
# (the skid-steer's kinematic track, wider than the wheels' own: ROS's diff_drive_controller
# multiplies the separation by 1.875 for it), and the front axle's support is the model's caster.
# The paper's circle at its own speed (0.5 m/s, half the Husky's 1.0 m/s limit: scale 1);
# config/robots/clearpath_husky/ holds all four paper scenarios (generated from this file by
# tools/robots-table.py generate).
#
# Sources (cited beside each number):
#   [urdf]    husky/husky husky_description/urdf/husky.urdf.xacro (commit dff7c81)
#   [wheel]   husky/husky husky_description/urdf/wheel.urdf.xacro (commit dff7c81)
#   [control] husky/husky husky_control/config/control.yaml (husky_velocity_controller)
# "estimate" marks a number no source gives; its comment says how it was made.
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: clearpath_husky
duration: 40.0                    # [s], the paper's circle
initial_pose: [0.0, 0.0, 0.0]
trajectory:
  type: circular
  centre: [0.0, 0.0]
  radius: 1.5                     # [m]: the paper's (scale 1)
  speed: 0.5                      # [m/s]: half the 1.0 m/s limit of [control]
  start_angle: -1.5707963267948966  # [rad], the paper's circle's start point (below the centre)
  direction: 1                    # counter-clockwise, as the paper's circle
robot:
  chassis_mass: 46.034            # [kg] [urdf] inertial_link mass (with the four wheels 56.58 kg)
  chassis_inertia: 0.7770595      # [kg m^2] estimate: chosen so that the model's yaw inertia about the axle midpoint
                                  # (I_c + m_c d^2 + 2 m_w L^2 + 2 I_m, d = 0.05 below) equals the URDF's, 4.0113:
                                  # inertial izz 2.0296 [urdf] + m_c (0.00065^2 + 0.085^2) + 4 x (wheel izz 0.02467 [wheel]
                                  # + 2.637 x (0.256^2 + 0.2854^2)), the wheels at wheelbase/2 = 0.256, track/2 = 0.2854
  wheel_mass: 5.274               # [kg] [wheel] 2 x 2.637: one side's two wheels
  wheel_spin_inertia: 0.08822     # [kg m^2] [wheel] 2 x iyy 0.04411 (the joint axis is y)
  wheel_diameter_inertia: 0.04934 # [kg m^2] [wheel] 2 x ixx 0.02467
  wheel_radius: 0.1651            # [m] [urdf] wheel_radius
  half_track: 0.535125            # [m] effective track / 2: [urdf] track 0.5708 x [control] wheel_separation_multiplier
                                  # 1.875 / 2 (skid-steer: the track that makes omega = (v_r - v_l) / (2 L) hold)
  com_offset: 0.05                # [m] estimate: [urdf] has inertial_link origin x = -0.00065 (and y = -0.085, not
                                  # modelled), on the axle midpoint, where a real Husky stands on both axles; the
                                  # one-axle model (a caster for the other axle) tumbles with it in MuJoCo (at 1.55 s,
                                  # pitch 61 deg): 5 cm ahead puts 20 % of the weight on the front stand-in
  com_height: 0.02918             # [m] [urdf] inertial z 0.062 less wheel_vertical_offset 0.03282
  caster_offset: 0.256            # [m] estimate: the front axle (wheelbase / 2 = 0.512 / 2 [urdf]) as the caster
  friction_coefficient: 0.8       # [-] estimate: rubber on a dry floor (the description gives none)
simulation: {control_period: 0.01, substeps: 10}
controller:
  type: fixed
  gains: {k_x: 1.0, k_y: 55.0, k_theta: 15.0}   # the paper's circle gains (scale 1)
  limits:
    v_max: 1.0                    # [m/s] [control] linear.x.max_velocity
    omega_max: 2.0                # [rad/s] [control] angular.z.max_velocity
    accel_max: 3.0                # [m/s^2] [control] linear.x.max_acceleration
    alpha_max: 6.0                # [rad/s^2] [control] angular.z.max_acceleration
  wheel_pd:                       # the paper's wheel loop bandwidth kept (kp / J = 73.6 1/s, kd / J = 0.294) with
    kp: 41.9                      # J = m R^2 / 4 + I R^2 / (4 L^2) + I_w = 0.569 kg m^2; estimate
    kd: 0.1675                    # [N m s^2/rad] kd / J = 0.294 1/s, as kp above
    derivative_filter: 0.02       # [s] the paper's T_f (config/scenarios/circular.yaml)
    torque_max: 15.0              # [N m] per side, estimate: the traction limit mu (m g / 2) R = 0.8 x 277.5 N x 0.1651 m
                                  # = 36.7 N m would allow more, but the wheels' reaction on the one-axle chassis then
                                  # lifts it off the caster in MuJoCo (pitch beyond 60 deg at 36 N m; 0.1 rad at 15)
    curvature_keeping: true
plant:
  actuator:                       # no motor data published with the description: both estimates
    stall_torque: 30.0            # [N m] estimate: twice torque_max, so the motor limits only near top speed
    no_load_speed: 7.57           # [rad/s] estimate: 1.25 x the wheel speed of the 1.0 m/s limit (6.06 rad/s)
mujoco:
  floor_friction: 0.8             # [-] the same estimate as robot.friction_coefficient
