"""backstep.mujoco: the project's controllers against the MuJoCo physics engine.

An optional extra (``pip install .[mujoco]``, MuJoCo from PyPI). Where the
core's plant is the planar reduced model (docs/theory.md), here the robot is a
solid body on a floor: contacts with friction, a caster, pitch and roll, and
wheels that may slip.

- :func:`generate_mjcf` / :func:`scenario_mjcf`: the MJCF of a RobotParams (a
  scenario's plant) with a free chassis whose frame is the axle midpoint, two
  wheel hinges with torque motors, a frictionless caster, a floor of friction mu;
- :class:`EngineRobot`: any MJCF (generated or your own: name its two wheel
  joints or actuators and its base body) read as the planar state
  [x, y, theta, v, omega] of the axle midpoint, plus slip, pitch, roll and
  normal forces;
- :func:`simulate`: backstep.simulate with MuJoCo in the plant's place; the
  same SimulationResult (log columns of the core plus ``EXTRA_COLUMNS``);
- :func:`open_loop`: the same torques on the engine and on the plant;
- :class:`EngineError`: a run the engine cannot carry on faithfully (diverged,
  non-finite, tumbled, a wheel off the floor for good) ends with it, naming the
  time and the cause and carrying the log up to then; no log holds a NaN.

Command line: ``python -m backstep mujoco SCENARIO.yaml --controller C
[--model robot.xml] --out DIR``. Scenario keys: ``mujoco.floor_friction``,
``mujoco.timestep``, ``mujoco.payload.mass``, ``mujoco.payload.offset``.
"""

try:
    import mujoco as _mujoco  # noqa: F401
except ImportError as e:  # pragma: no cover - depends on the installation
    raise ImportError("backstep.mujoco needs MuJoCo: pip install '.[mujoco]' from the repository "
                      "(or pip install mujoco)") from e

from .loop import (AIRBORNE_SECONDS, TUMBLE_ANGLE, EngineError, OpenLoop, engine_name, make_robot, mismatches,
                   open_loop, run_loop, simulate)
from .model import (BASE_BODY, LEFT_WHEEL, RIGHT_WHEEL, Geometry, ModelError, generate_mjcf, geometry_of,
                    scenario_mjcf, static_normal_forces)
from .robot import EXTRA_COLUMNS, EXTRA_UNITS, EngineRobot

__all__ = ["AIRBORNE_SECONDS", "BASE_BODY", "EXTRA_COLUMNS", "EXTRA_UNITS", "EngineError", "EngineRobot", "Geometry", "LEFT_WHEEL", "ModelError",
           "OpenLoop", "RIGHT_WHEEL", "engine_name", "generate_mjcf", "geometry_of", "make_robot", "mismatches", "open_loop",
           "run_loop", "scenario_mjcf", "simulate", "static_normal_forces", "TUMBLE_ANGLE"]
