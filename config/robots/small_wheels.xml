<!-- A hand-written differential-drive robot, not the generated one: smaller wheels on a
     narrower track, the caster behind the axle, the centre of mass behind the axle and above
     it, the wheel joints' axes pointing outwards (the right wheel turns backwards for a
     positive joint speed) and geared motors. The loop only needs the names:

       python -m backstep mujoco config/robots/small_wheels.yaml --controller fixed \
           --model config/robots/small_wheels.xml --right-wheel drive_R --left-wheel drive_L \
           --base base_link --out out/small_wheels

     config/robots/small_wheels.yaml is the scenario with the matching nominal robot.
     Masses and inertias: a 12 kg box 0.40 x 0.34 x 0.08 m; 0.4 kg disc wheels, R 0.07 m,
     0.03 m wide (I_w = m R^2 / 2, I_m = m (3 R^2 + w^2) / 12). -->
<mujoco model="small_wheels">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 0.05" friction="0.9 0.005 0.0001"/>
    <body name="base_link" pos="0 0 0.07">
      <freejoint/>
      <inertial pos="-0.03 0 0.02" mass="12" diaginertia="0.1220 0.1664 0.2756"/>
      <geom name="deck" type="box" size="0.20 0.17 0.04" pos="-0.03 0 0.02" contype="0" conaffinity="0"
            rgba="0.6 0.6 0.2 1"/>
      <!-- a ball caster 0.18 m behind the axle, its bottom level with the tyres' -->
      <geom name="rear_ball" type="sphere" size="0.02" pos="-0.18 0 -0.05" condim="1" priority="1"
            friction="0 0 0"/>
      <body name="wheel_R" pos="0 -0.19 0">
        <joint name="wheel_R_joint" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.00052 0.00098 0.00052"/>
        <geom name="tyre_R" type="sphere" size="0.07" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="wheel_L" pos="0 0.19 0">
        <joint name="wheel_L_joint" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.00052 0.00098 0.00052"/>
        <geom name="tyre_L" type="sphere" size="0.07" rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="drive_R" joint="wheel_R_joint" gear="2"/>
    <motor name="drive_L" joint="wheel_L_joint" gear="2"/>
  </actuator>
</mujoco>
