# The default robot: a 17 kg chassis about 0.5 m square on two
# 0.5 kg disc wheels with some width. Physically consistent: a rigid wheel has
# wheel_spin_inertia <= 2 * wheel_diameter_inertia and <= wheel_mass * wheel_radius^2.
# Keys and ranges: config/README.md (or `backstep keys`).
robot:
  chassis_mass: 17.0              # m_c [kg]
  chassis_inertia: 0.537          # I_c [kg m^2], yaw, about the chassis centre of mass
  wheel_mass: 0.5                 # m_w [kg], each wheel
  wheel_spin_inertia: 0.0023      # I_w [kg m^2], about the axle
  wheel_diameter_inertia: 0.0012  # I_m [kg m^2], about a diameter
  wheel_radius: 0.095             # R [m]
  half_track: 0.24                # L [m], wheel-to-centre distance
  com_offset: 0.05                # d [m], centre of mass ahead of the axle midpoint A
  # The supports (the planar dynamics do not use them; the traction and
  # tipping limits and a physics engine do):
  com_height: 0.0                 # h [m], chassis centre of mass at axle height
  caster_offset: 0.25             # c [m], the caster 25 cm ahead of the axle
  friction_coefficient: 0.8       # mu [-], rubber on a dry floor
