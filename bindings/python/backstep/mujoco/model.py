"""The MJCF of a differential-drive robot, generated from the core's RobotParams.

The model is the planar plant's robot made solid (docs/theory.md, "Dynamics"):

- ``chassis``: a free body whose frame is the axle midpoint A (x forward, y
  left, z up), mass m_c at (d, 0, com_height), yaw inertia I_c about its
  centre of mass; pitch and roll inertias those of a uniform box of square
  footprint and height ``chassis_height`` with that yaw inertia
  (I_xx = I_yy = I_c / 2 + m_c h^2 / 12);
- ``right_wheel``, ``left_wheel``: hinges about +y at (0, -L, 0) and (0, L, 0)
  (a positive wheel speed drives forward), mass m_w, inertia
  diag(I_m, I_w, I_m), viscous friction b_w as joint damping, a torque motor
  each (``right_motor``, ``left_motor``, gear 1, unlimited: the controllers
  saturate); the tyre is a sphere of radius R, so the wheel touches the
  floor at one point below its centre and rolls without the scrubbing torque
  of a wide contact patch (the planar model has none);
- ``caster``: a frictionless sphere on the chassis at ``caster_offset``
  ahead of A (negative: behind), level with the wheels' contact points;
- the floor: a plane with sliding friction mu (the floor's friction decides
  every wheel contact), elliptic friction cones, and stiff contacts:
  solref time constant 2 x the timestep (MuJoCo's smallest stable value;
  ``contact_time_constant`` to choose another),
  solimp (0.99, 0.999, 1 mm), impratio 10 and the no-slip solver, so that a
  wheel within its friction cone does not creep;
- an optional point-mass payload fixed to the chassis at an offset from A.

Nothing is fixed silently: parameters that no rigid body could have (MuJoCo's
inequality I_a + I_b >= I_c for the wheel's principal inertias, a chassis box
that would sit in the floor) raise :class:`ModelError` naming the parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional, Sequence

from .. import _core

__all__ = ["Geometry", "ModelError", "generate_mjcf", "scenario_mjcf", "geometry_of", "static_normal_forces",
           "GRAVITY", "RIGHT_WHEEL", "LEFT_WHEEL", "BASE_BODY"]

GRAVITY = 9.81  # [m/s^2], the model's <option gravity>
RIGHT_WHEEL, LEFT_WHEEL, BASE_BODY = "right_wheel", "left_wheel", "chassis"


class ModelError(ValueError):
    """A robot that cannot be made into a MuJoCo model, or a model the loop cannot drive."""


@dataclass(frozen=True)
class Geometry:
    """What the planar model does not need but a solid robot has [m].

    com_height and caster_offset are the robot.com_height and
    robot.caster_offset keys where RobotParams has them (:func:`geometry_of`).
    """

    com_height: float = 0.0       #: chassis centre of mass above the axle
    caster_offset: float = 0.25   #: caster contact point ahead (+) or behind (-) A
    caster_radius: float = 0.03   #: the caster ball
    chassis_height: float = 0.10  #: height of the chassis box (sets its pitch and roll inertias)
    tyre_width: float = 0.04      #: drawn only: the tyre's contact is a point

    def validate(self, wheel_radius: float) -> None:
        for name in ("com_height", "caster_offset", "caster_radius", "chassis_height", "tyre_width"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ModelError(f"geometry.{name} = {v}: expected a finite number [m]")
        for name in ("caster_radius", "chassis_height", "tyre_width"):
            if getattr(self, name) <= 0:
                raise ModelError(f"geometry.{name} = {getattr(self, name)}: expected a number > 0 [m]")
        if abs(self.caster_offset) <= self.caster_radius:
            raise ModelError(f"robot.caster_offset = {self.caster_offset}: expected |caster_offset| > the caster's "
                             f"radius {self.caster_radius} m (the caster cannot sit on the axle)")
        if self.caster_radius > wheel_radius:
            raise ModelError(f"geometry.caster_radius = {self.caster_radius}: expected <= robot.wheel_radius = "
                             f"{wheel_radius} m (the caster hangs below the chassis, level with the tyres)")
        clearance = wheel_radius + self.com_height - self.chassis_height / 2
        if clearance <= 0:
            raise ModelError(f"robot.com_height = {self.com_height}: the chassis box (height {self.chassis_height} m, "
                             f"centred on the centre of mass) would reach {-clearance:.3g} m into the floor; expected "
                             f"com_height > chassis_height / 2 - wheel_radius = "
                             f"{self.chassis_height / 2 - wheel_radius:.6g} m")


def geometry_of(robot: _core.RobotParams, base: Optional[Geometry] = None) -> Geometry:
    """``base`` (default Geometry()) with com_height and caster_offset taken from the
    robot's own keys (robot.com_height, robot.caster_offset) when RobotParams has them."""
    g = base or Geometry()
    fields = {name: float(getattr(robot, name)) for name in ("com_height", "caster_offset") if hasattr(robot, name)}
    return replace(g, **fields) if fields else g


def _check_robot(robot: _core.RobotParams) -> None:
    try:
        robot.validate()
    except ValueError as e:
        raise ModelError(f"robot: {e}") from None
    # MuJoCo's compiler rejects a body whose principal inertias break
    # I_a + I_b >= I_c (or "fixes" them with balanceinertia): say which key.
    i_w, i_m = robot.wheel_spin_inertia, robot.wheel_diameter_inertia
    if i_m + i_m < i_w:
        raise ModelError(
            f"robot.wheel_spin_inertia = {i_w:.9g} kg m^2 > 2 * robot.wheel_diameter_inertia = {2 * i_m:.9g}: the "
            f"wheel's principal inertias (I_m, I_w, I_m) break the rigid-body inequality I_m + I_m >= I_w that MuJoCo "
            f"requires (a thin disc has I_w = 2 I_m); raise wheel_diameter_inertia or lower wheel_spin_inertia")


def _num(v: float) -> str:
    return repr(float(v))


def _vec(*v: float) -> str:
    return " ".join(_num(x) for x in v)


def generate_mjcf(robot: _core.RobotParams, *, viscous_friction: float = 0.0, floor_friction: float = 1.0,
                  timestep: float = 0.001, payload_mass: float = 0.0,
                  payload_offset: Sequence[float] = (0.0, 0.0, 0.0), geometry: Optional[Geometry] = None,
                  contact_time_constant: Optional[float] = None, name: str = "backstep_diff_drive") -> str:
    """The MJCF text of the robot (see the module's docstring for what is where).

    viscous_friction is b_w [N m s/rad] (plant.friction.viscous), floor_friction mu,
    timestep the engine's step [s], payload_* a point mass [kg] at [forward, left, up] from A [m],
    contact_time_constant the contacts' solref time constant [s] (default 2 x timestep, the stiffest
    MuJoCo integrates stably; MuJoCo's own default is 0.02). Raises ModelError for a robot no rigid
    body could be.
    """
    _check_robot(robot)
    g = geometry_of(robot, geometry)
    r = robot.wheel_radius
    g.validate(r)
    checks = {"plant.friction.viscous": (viscous_friction, 0.0), "mujoco.floor_friction": (floor_friction, None),
              "mujoco.timestep": (timestep, None), "mujoco.payload.mass": (payload_mass, 0.0)}
    for key, (v, lowest) in checks.items():
        if not (math.isfinite(v) and (v >= lowest if lowest is not None else v > 0)):
            raise ModelError(f"{key} = {v}: expected a finite number {'>= 0' if lowest is not None else '> 0'}")
    offset = [float(x) for x in payload_offset]
    if len(offset) != 3 or not all(math.isfinite(x) for x in offset):
        raise ModelError(f"mujoco.payload.offset = {list(payload_offset)}: expected 3 finite numbers [m]")

    m_c, i_c, half = robot.chassis_mass, robot.chassis_inertia, robot.half_track
    d, h = robot.com_offset, g.chassis_height
    i_pitch_roll = i_c / 2 + m_c * h * h / 12
    side = math.sqrt(6 * i_c / m_c)  # the square footprint whose yaw inertia is I_c
    # Contacts as stiff as MuJoCo integrates stably at this timestep, unless asked otherwise.
    tc = 2 * timestep if contact_time_constant is None else float(contact_time_constant)
    if not (math.isfinite(tc) and tc >= 2 * timestep * (1 - 1e-12)):
        raise ModelError(f"contact_time_constant = {tc}: expected >= 2 x the timestep = {2 * timestep:g} s "
                         f"(MuJoCo would raise it there silently)")
    solref = _vec(tc, 1.0)
    solimp = "0.99 0.999 0.001"
    wheel_inertia = _vec(robot.wheel_diameter_inertia, robot.wheel_spin_inertia, robot.wheel_diameter_inertia)

    def wheel(side_name: str, y: float, colour: str) -> str:
        return f"""
      <body name="{side_name}_wheel" pos="{_vec(0, y, 0)}">
        <joint name="{side_name}_wheel" type="hinge" axis="0 1 0" damping="{_num(viscous_friction)}"/>
        <inertial pos="0 0 0" mass="{_num(robot.wheel_mass)}" diaginertia="{wheel_inertia}"/>
        <geom name="{side_name}_tyre" type="sphere" size="{_num(r)}" class="contact" rgba="0 0 0 0"/>
        <geom name="{side_name}_tyre_shape" type="cylinder" size="{_vec(r, g.tyre_width / 2)}" euler="1.5707963267948966 0 0"
              class="visual" rgba="{colour}"/>
      </body>"""

    payload = ""
    if payload_mass > 0:
        payload = f"""
      <body name="payload" pos="{_vec(*offset)}">
        <inertial pos="0 0 0" mass="{_num(payload_mass)}" diaginertia="0 0 0"/>
        <geom name="payload_shape" type="sphere" size="0.04" class="visual" rgba="0.8 0.3 0.1 1"/>
      </body>"""

    return f"""<!-- Generated by backstep.mujoco.generate_mjcf from RobotParams: do not edit (regenerate instead). -->
<mujoco model="{name}">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_num(timestep)}" gravity="0 0 {_num(-GRAVITY)}" integrator="implicitfast" cone="elliptic"
          impratio="10" noslip_iterations="10"/>
  <default>
    <default class="contact">
      <geom condim="3" solref="{solref}" solimp="{solimp}"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="0 0 0.05" class="contact" priority="1"
          friction="{_num(floor_friction)} 0 0" rgba="0.8 0.8 0.8 1"/>
    <body name="{BASE_BODY}" pos="{_vec(0, 0, r)}">
      <freejoint name="base"/>
      <inertial pos="{_vec(d, 0, g.com_height)}" mass="{_num(m_c)}" diaginertia="{_vec(i_pitch_roll, i_pitch_roll, i_c)}"/>
      <geom name="chassis_shell" type="box" size="{_vec(side / 2, side / 2, h / 2)}" pos="{_vec(d, 0, g.com_height)}"
            class="contact" rgba="0.2 0.4 0.8 0.6"/>
      <geom name="caster" type="sphere" size="{_num(g.caster_radius)}"
            pos="{_vec(g.caster_offset, 0, g.caster_radius - r)}" class="contact" condim="1" priority="2"
            friction="0 0 0" rgba="0.3 0.3 0.3 1"/>{wheel("right", -half, "0.1 0.1 0.1 1")}{wheel("left", half, "0.1 0.1 0.1 1")}{payload}
    </body>
  </worldbody>
  <actuator>
    <motor name="right_motor" joint="right_wheel" gear="1"/>
    <motor name="left_motor" joint="left_wheel" gear="1"/>
  </actuator>
</mujoco>
"""


def scenario_mjcf(cfg: _core.ScenarioConfig, geometry: Optional[Geometry] = None,
                  contact_time_constant: Optional[float] = None) -> str:
    """The MJCF of a scenario's simulated robot (its plant: plant.robot, plant.friction.viscous) with
    the scenario's mujoco.* settings (floor friction, timestep, payload)."""
    mj = cfg.mujoco
    return generate_mjcf(cfg.plant.robot, viscous_friction=cfg.plant.friction.viscous,
                         floor_friction=mj.floor_friction, timestep=mj.engine_timestep(cfg.control_period),
                         payload_mass=mj.payload_mass, payload_offset=list(mj.payload_offset), geometry=geometry,
                         contact_time_constant=contact_time_constant, name=f"backstep_{cfg.name}")


def static_normal_forces(robot: _core.RobotParams, geometry: Optional[Geometry] = None, payload_mass: float = 0.0,
                         payload_offset: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple:
    """(N_right, N_left, N_caster) [N] of the robot at rest, from the rigid-body moment balance
    about the axle (pitch) and about the forward axis through A (roll). A negative N_caster means
    the robot cannot rest on its caster (it tips back onto the chassis)."""
    g = geometry_of(robot, geometry)
    mp, (xp, yp, _) = payload_mass, payload_offset
    weight = GRAVITY * (robot.chassis_mass + 2 * robot.wheel_mass + mp)
    n_caster = GRAVITY * (robot.chassis_mass * robot.com_offset + mp * xp) / g.caster_offset
    wheels = weight - n_caster
    n_left = (wheels + GRAVITY * mp * yp / robot.half_track) / 2
    return float(wheels - n_left), float(n_left), float(n_caster)
