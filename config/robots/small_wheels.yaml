# The circle of scenarios/circular.yaml for the hand-written robot of small_wheels.xml: the
# controller's nominal robot is that robot (the loop reads its motion from the engine; the
# controller still needs its geometry and masses). Run it with
#   python -m backstep mujoco config/robots/small_wheels.yaml --controller fixed \
#       --model config/robots/small_wheels.xml --right-wheel drive_R --left-wheel drive_L \
#       --base base_link --out out/small_wheels
# Keys, units and ranges: config/README.md (or `backstep keys`).
name: small_wheels
duration: 20.0
initial_pose: [0.0, 0.0, 0.0]
trajectory:
  type: circular
  centre: [0.0, 0.0]
  radius: 1.5
  speed: 0.5
  start_angle: -1.5707963267948966
  direction: 1
robot:
  chassis_mass: 12.0              # m_c [kg]
  chassis_inertia: 0.2756         # I_c [kg m^2], yaw, about the chassis centre of mass
  wheel_mass: 0.4                 # m_w [kg]
  wheel_spin_inertia: 0.00098     # I_w [kg m^2]
  wheel_diameter_inertia: 0.00052 # I_m [kg m^2]
  wheel_radius: 0.07              # R [m]
  half_track: 0.19                # L [m]
  com_offset: -0.03               # d [m]: behind the axle
controller:
  wheel_pd:
    # The wheels' traction limit is mu N R = 0.9 x 53 N x 0.07 m = 3.3 N m: above it they skid.
    torque_max: 2.5               # per-wheel |tau| limit [N m]
