# ROBOTIS TurtleBot3 Burger: a two-wheel differential drive (Dynamixel XL430-W250 on each
# wheel, a ball caster behind). The paper's circle scaled to its speed (0.11 m/s, half
# its 0.22 m/s top speed); config/robots/turtlebot3_burger/ holds all four paper scenarios
# scaled the same way (generated from this file by tools/robots-table.py generate).
#
# Sources (cited beside each number):
#   [urdf]  ROBOTIS-GIT/turtlebot3 turtlebot3_description/urdf/turtlebot3_burger.urdf (commit da785b7)
#   [node]  ROBOTIS-GIT/turtlebot3 turtlebot3_node/param/burger.yaml (wheels.separation, wheels.radius)
#   [teleop] ROBOTIS-GIT/turtlebot3 turtlebot3_teleop/turtlebot3_teleop/script/teleop_keyboard.py
#            (BURGER_MAX_LIN_VEL, BURGER_MAX_ANG_VEL)
#   [nav2]  ROBOTIS-GIT/turtlebot3 turtlebot3_navigation2/param/burger.yaml (velocity_smoother max_accel)
#   [xl430] ROBOTIS e-Manual, XL430-W250 specifications, https://emanual.robotis.com/docs/en/dxl/x/xl430-w250/
#           (the 12.0 V column; the wheel is on the servo's horn, so its gear is included). Not re-read in
#           this session (the page was not reachable here): values as published there, to be checked.
#   [manual] ROBOTIS e-Manual, TurtleBot3 features, https://emanual.robotis.com/docs/en/platform/turtlebot3/features/
#           (weight 1 kg with SBC, battery and sensors)
# "estimate" marks a number no source gives; its comment says how it was made.
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: turtlebot3_burger
duration: 40.0                    # [s], the paper's circle
initial_pose: [0.0, 0.0, 0.0]     # at the centre, as the paper's circle
trajectory:
  type: circular
  centre: [0.0, 0.0]
  radius: 0.33                    # [m]: the paper's 1.5 m x 0.22 (speed 0.11 / 0.5)
  speed: 0.11                     # [m/s]: half the 0.22 m/s top speed [teleop]
  start_angle: -1.5707963267948966  # [rad], the paper's circle's start point (below the centre)
  direction: 1                    # counter-clockwise, as the paper's circle
robot:
  chassis_mass: 0.94473504        # [kg] [urdf] base_link 0.82573504 + caster_back_link 0.005 + base_scan 0.114
                                  # (with the wheels 1.0017 kg: the 1 kg of [manual])
  chassis_inertia: 0.0021788521   # [kg m^2] [urdf] base_link izz 2.0064271e-03 + the lidar as a disc
                                  # 0.114 x 0.055^2 / 2 (estimate: the URDF's 0.001 for base_scan is a placeholder)
  wheel_mass: 0.02849894          # [kg] [urdf] wheel_left_link mass 2.8498940e-02
  wheel_spin_inertia: 2.0712558e-05     # [kg m^2] [urdf] wheel izz (the joint axis is the link's z)
  wheel_diameter_inertia: 1.117558e-05  # [kg m^2] [urdf] wheel ixx
  wheel_radius: 0.033             # [m] [urdf] tyre cylinder radius; [node] wheels.radius 0.033
  half_track: 0.080               # [m] [urdf] wheel joints at y = +-0.08; [node] wheels.separation 0.160
  com_offset: -0.032              # [m] estimate: the centre of the chassis collision box [urdf] (x = -0.032);
                                  # the URDF puts base_link's inertial at the axle, which no real chassis has
  com_height: 0.047               # [m] estimate: that box's centre (z 0.070) above the axle (z 0.023) [urdf]
  caster_offset: -0.081           # [m] [urdf] caster_back_joint x = -0.081
  friction_coefficient: 0.8       # [-] estimate: rubber tyre on a dry indoor floor (as config/robot.yaml)
simulation: {control_period: 0.01, substeps: 10}
controller:
  type: fixed
  gains:                          # the paper's circle gains, unscaled: scaled with the path (k_y / 0.22^2,
    k_x: 1.0                      # k_theta / 0.22) they chatter on the omega and alpha limits
    k_y: 55.0                     # [1/m^2]   (docs/results/robots.md shows both)
    k_theta: 15.0                 # [1/m]
  limits:
    v_max: 0.22                   # [m/s] [teleop] BURGER_MAX_LIN_VEL
    omega_max: 2.84               # [rad/s] [teleop] BURGER_MAX_ANG_VEL
    accel_max: 2.5                # [m/s^2] [nav2] velocity_smoother max_accel[0]
    alpha_max: 3.2                # [rad/s^2] [nav2] velocity_smoother max_accel[2]
  wheel_pd:                       # the paper's wheel loop bandwidth kept: kp / J = 73.6 1/s, kd / J = 0.294, with
    kp: 0.0326                    # J = m R^2 / 4 + I R^2 / (4 L^2) + I_w = 4.44e-4 kg m^2 the inertia one wheel drives
    kd: 0.00013                   # (the paper robot's kp 5 / J 0.068); estimate: the firmware's own loop is not used
    derivative_filter: 0.02       # [s] the paper's T_f (config/scenarios/circular.yaml)
    torque_max: 0.12              # [N m] estimate: the traction limit mu (m g / 2) R = 0.8 x 4.91 N x 0.033 m = 0.13 N m
                                  # (above it the tyres skid; the motor could give 1.5 N m [xl430])
    curvature_keeping: true
plant:
  actuator:
    stall_torque: 1.5             # [N m] [xl430] stall torque 1.5 N m at 12.0 V (1.4 N m at 11.1 V)
    no_load_speed: 6.3879         # [rad/s] [xl430] no-load speed 61 rpm at 12.0 V (57 rpm at 11.1 V)
mujoco:
  floor_friction: 0.8             # [-] the same estimate as robot.friction_coefficient
