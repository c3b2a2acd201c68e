# ROBOTIS TurtleBot3 Waffle Pi: a two-wheel differential drive (Dynamixel XM430-W210 on each
# wheel, two ball casters behind). The paper's circle scaled to its speed (0.13 m/s, half its
# 0.26 m/s top speed); config/robots/turtlebot3_waffle_pi/ holds all four paper scenarios scaled
# the same way (generated from this file by tools/robots-table.py generate).
#
# Sources (cited beside each number):
#   [urdf]  ROBOTIS-GIT/turtlebot3 turtlebot3_description/urdf/turtlebot3_waffle_pi.urdf (commit da785b7)
#   [node]  ROBOTIS-GIT/turtlebot3 turtlebot3_node/param/waffle_pi.yaml (wheels.separation, wheels.radius)
#   [teleop] ROBOTIS-GIT/turtlebot3 turtlebot3_teleop/turtlebot3_teleop/script/teleop_keyboard.py
#            (WAFFLE_MAX_LIN_VEL, WAFFLE_MAX_ANG_VEL)
#   [nav2]  ROBOTIS-GIT/turtlebot3 turtlebot3_navigation2/param/waffle_pi.yaml (velocity_smoother max_accel)
#   [xm430] ROBOTIS e-Manual, XM430-W210 specifications, https://emanual.robotis.com/docs/en/dxl/x/xm430-w210/
#           (the 12.0 V column; the wheel is on the servo's horn, so its gear is included). Not re-read in
#           this session (the page was not reachable here): values as published there, to be checked.
#   [manual] ROBOTIS e-Manual, TurtleBot3 features, https://emanual.robotis.com/docs/en/platform/turtlebot3/features/
#           (weight 1.8 kg with SBC, battery and sensors)
# "estimate" marks a number no source gives; its comment says how it was made.
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: turtlebot3_waffle_pi
duration: 40.0                    # [s], the paper's circle
initial_pose: [0.0, 0.0, 0.0]
trajectory:
  type: circular
  centre: [0.0, 0.0]
  radius: 0.39                    # [m]: the paper's 1.5 m x 0.26 (speed 0.13 / 0.5)
  speed: 0.13                     # [m/s]: half the 0.26 m/s top speed [teleop]
  start_angle: -1.5707963267948966  # [rad], the paper's circle's start point (below the centre)
  direction: 1                    # counter-clockwise, as the paper's circle
robot:
  chassis_mass: 1.74300212        # [kg] estimate: the 1.8 kg of [manual] less the two wheels [urdf]; the URDF's
                                  # links other than the wheels sum to 1.497 kg (base 1.3729096, casters 2 x 0.005, lidar 0.114)
  chassis_inertia: 0.017215837    # [kg m^2] estimate: [urdf] base_link izz 1.4612727e-02 + the lidar as a disc
                                  # (0.114 x 0.055^2 / 2), scaled by 1.743 / 1.497 to the weight of [manual]
  wheel_mass: 0.02849894          # [kg] [urdf] wheel mass 2.8498940e-02
  wheel_spin_inertia: 2.0712558e-05     # [kg m^2] [urdf] wheel izz (the joint axis is the link's z)
  wheel_diameter_inertia: 1.117558e-05  # [kg m^2] [urdf] wheel ixx
  wheel_radius: 0.033             # [m] [urdf] tyre cylinder radius; [node] wheels.radius 0.033
  half_track: 0.1435              # [m] [node] wheels.separation 0.287 (the odometry's; [urdf] has y = +-0.144)
  com_offset: -0.064              # [m] estimate: the centre of the chassis collision box [urdf] (x = -0.064);
                                  # the URDF puts base_link's inertial at the axle
  com_height: 0.024               # [m] estimate: that box's centre (z 0.047) above the axle (z 0.023) [urdf]
  caster_offset: -0.177           # [m] [urdf] caster_back_{left,right}_joint x = -0.177 (two casters, one here)
  friction_coefficient: 0.8       # [-] estimate: rubber tyre on a dry indoor floor
simulation: {control_period: 0.01, substeps: 10}
controller:
  type: fixed
  gains:                          # the paper's circle gains, unscaled: scaled with the path (k_y / 0.26^2,
    k_x: 1.0                      # k_theta / 0.26) they chatter on the omega and alpha limits
    k_y: 55.0                     # [1/m^2]   (docs/results/robots.md shows both)
    k_theta: 15.0                 # [1/m]
  limits:
    v_max: 0.26                   # [m/s] [teleop] WAFFLE_MAX_LIN_VEL
    omega_max: 1.82               # [rad/s] [teleop] WAFFLE_MAX_ANG_VEL
    accel_max: 2.5                # [m/s^2] [nav2] velocity_smoother max_accel[0]
    alpha_max: 3.2                # [rad/s^2] [nav2] velocity_smoother max_accel[2]
  wheel_pd:                       # the paper's wheel loop bandwidth kept (kp / J = 73.6 1/s, kd / J = 0.294) with
    kp: 0.0624                    # J = m R^2 / 4 + I R^2 / (4 L^2) + I_w = 8.49e-4 kg m^2; estimate
    kd: 0.00025                   # [N m s^2/rad] kd / J = 0.294 1/s, as kp above
    derivative_filter: 0.02       # [s] the paper's T_f (config/scenarios/circular.yaml)
    torque_max: 0.23              # [N m] estimate: the traction limit mu (m g / 2) R = 0.8 x 8.83 N x 0.033 m = 0.233 N m
                                  # (above it the tyres skid; the motor could give 3.0 N m [xm430])
    curvature_keeping: true
plant:
  actuator:
    stall_torque: 3.0             # [N m] [xm430] stall torque 3.0 N m at 12.0 V
    no_load_speed: 8.0634         # [rad/s] [xm430] no-load speed 77 rpm at 12.0 V
mujoco:
  floor_friction: 0.8             # [-] the same estimate as robot.friction_coefficient
