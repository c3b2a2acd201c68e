"""The closed loop against MuJoCo, and the open-loop check against the plant.

The loop is the core's (include/backstep/simulation.hpp) with the engine in
the plant's place: at t_k = k T the controller steps on what the scenario's
sensors (`sensors.*`, the core's SensorModel) make of the engine's state and
of its wheel joints' angles (the encoders), its torques are held over
[t_k, t_k + T) while the engine takes T / timestep steps (through the
scenario's motor model `plant.actuator.*` at each engine step, and with the
torque disturbance added at each, as the plant adds it at each RK4 stage),
and row k of the log holds that state and those commands. A faulted step's
zero torque is applied and counted. The log is handed to the core (RecordedRun), so metrics,
metrics.json and log.csv come from the same code as backstep.simulate's.
"""

from __future__ import annotations

import math
import os
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Dict, Iterator, List, Optional, Sequence, Union

import mujoco
import numpy as np

from .. import _core
from ..simulate import ScenarioLike, SimulationResult, scenario_config
from .._yaml import Overrides
from .model import BASE_BODY, LEFT_WHEEL, RIGHT_WHEEL, Geometry, ModelError, scenario_mjcf
from .robot import EXTRA_COLUMNS, EXTRA_UNITS, EngineRobot

__all__ = ["simulate", "make_robot", "run_loop", "mismatches", "open_loop", "OpenLoop", "engine_name", "EngineError",
           "TUMBLE_ANGLE", "AIRBORNE_SECONDS"]

ModelPath = Union[str, "os.PathLike[str]"]

#: |pitch| or |roll| beyond this [rad] and the robot is no longer on its wheels, the planar model's premise.
TUMBLE_ANGLE = math.radians(60.0)
#: A wheel carrying no load for this long [s] has left the floor for good (a bump lifts it for a few periods).
AIRBORNE_SECONDS = 1.0


class EngineError(RuntimeError):
    """The engine run ended before its duration, at `t` [s], for `cause`:

    - ``"diverged"``: MuJoCo's bad-state warnings (it would reset its data: a silent jump);
    - ``"non-finite"``: a state, contact force or slip value that is NaN or Inf;
    - ``"tumbled"``: |pitch| or |roll| beyond :data:`TUMBLE_ANGLE`;
    - ``"airborne"``: a wheel without load for :data:`AIRBORNE_SECONDS`.

    `rows` is the log up to `t` (column name -> array: the core's columns, then EXTRA_COLUMNS),
    every value finite, so the events before the end can be read; None from open_loop."""

    def __init__(self, message: str, cause: str, t: float) -> None:
        super().__init__(message)
        self.cause, self.t = cause, t
        self.rows: Optional[Dict[str, np.ndarray]] = None


def engine_name() -> str:
    return f"mujoco {mujoco.__version__}"


def _steps_per_period(cfg: _core.ScenarioConfig, timestep: float, source: str) -> int:
    n = int(round(cfg.control_period / timestep))
    if n < 1 or abs(n * timestep - cfg.control_period) > 1e-9 * cfg.control_period:
        raise ModelError(f"{source}: timestep {timestep:g} s does not divide simulation.control_period = "
                         f"{cfg.control_period:g} s (set mujoco.timestep to a divisor)")
    return n


def make_robot(cfg: _core.ScenarioConfig, model: Optional[ModelPath] = None, *, right_wheel: str = RIGHT_WHEEL,
               left_wheel: str = LEFT_WHEEL, base: str = BASE_BODY, geometry: Optional[Geometry] = None,
               contact_time_constant: Optional[float] = None) -> EngineRobot:
    """The engine's robot for a scenario: generated from its plant (model None) or loaded from an
    MJCF file with its wheel joints (or actuators) and base body named.

    A loaded model keeps its own contacts, friction and masses; the scenario sets its timestep
    (mujoco.timestep, or when that is 0 the longest divisor of the control period not above the
    model's own) and adds mujoco.payload to its base body.
    """
    if model is None:
        return EngineRobot.from_xml(scenario_mjcf(cfg, geometry, contact_time_constant),
                                    source=f"<generated model of {cfg.name}>")
    robot = EngineRobot.from_file(model, right_wheel=right_wheel, left_wheel=left_wheel, base=base)
    mj = cfg.mujoco
    own = robot.model.opt.timestep
    dt = mj.timestep if mj.timestep > 0 else cfg.control_period / math.ceil(cfg.control_period / own - 1e-9)
    if mj.payload_mass > 0:
        robot = _with_payload(robot, model, mj.payload_mass, list(mj.payload_offset), names=dict(
            right_wheel=right_wheel, left_wheel=left_wheel, base=base))
    robot.model.opt.timestep = dt
    return robot


def _with_payload(robot: EngineRobot, path: ModelPath, mass: float, offset: Sequence[float], names: dict) -> EngineRobot:
    """The model of `path` with a point mass fixed to its base body at `offset` [forward, left, up] from A."""
    m, d = robot.model, robot.data
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    right, left = d.xanchor[robot.right.joint], d.xanchor[robot.left.joint]
    fwd, lat = robot._axes()
    up = np.cross(fwd, lat)
    world = (right + left) / 2 + offset[0] * fwd + offset[1] * lat + offset[2] * up
    rot = d.xmat[robot.base].reshape(3, 3)
    local = rot.T @ (world - d.xpos[robot.base])
    spec = mujoco.MjSpec.from_file(os.fspath(path))
    base = spec.body(names["base"])
    body = base.add_body(name="backstep_payload", pos=local.tolist())
    body.mass = float(mass)
    body.inertia = [0.0, 0.0, 0.0]
    body.explicitinertial = True
    return EngineRobot(spec.compile(), source=os.fspath(path), **names)


def mismatches(cfg: _core.ScenarioConfig, robot: EngineRobot) -> List[str]:
    """What of `robot` (at rest after reset) the planar model and the scenario do not have: supports
    with friction besides the two wheels (EngineRobot.extra_supports), actuators weaker than the
    controller's torque limit. One sentence each; empty when the engine runs the scenario's robot."""
    found = [f"{robot.source}: {s}: the planar model has only the two wheels and a frictionless caster"
             for s in robot.extra_supports()]
    limit, asked = robot.torque_limit(), cfg.controller.backstepping.wheel_pd.torque_max
    if limit < asked * (1 - 1e-9):
        found.append(f"{robot.source}: the wheel actuators deliver at most {limit:.4g} N m (their ctrlrange / "
                     f"forcerange), below controller.wheel_pd.torque_max = {asked:g}: set it to {limit:.4g} or less")
    return found


def run_loop(cfg: _core.ScenarioConfig, robot: EngineRobot, controller: Optional[str] = "fixed", *,
             on_mismatch: str = "refuse") -> SimulationResult:
    """One scenario with one controller (None: the scenario's controller.type) against `robot`.

    on_mismatch: what to do with a robot the planar model cannot stand for (:func:`mismatches`):
    ``"refuse"`` (ModelError naming each) or ``"warn"`` (run; the sentences in result.warnings)."""
    if on_mismatch not in ("refuse", "warn"):
        raise ValueError(f"on_mismatch = {on_mismatch!r}: expected 'refuse' or 'warn'")
    T = cfg.control_period
    n = _steps_per_period(cfg, robot.timestep, robot.source)
    robot.reset(cfg.initial_pose, cfg.initial_velocity)
    found = mismatches(cfg, robot)
    if found and on_mismatch == "refuse":
        raise ModelError("; ".join(found) + " (on_mismatch='warn', or --on-mismatch warn, runs it anyway)")
    trajectory = _core.make_trajectory(cfg.trajectory)
    ctrl = _core.make_controller(cfg, controller or "")
    planner = _planner(cfg, ctrl, trajectory)
    disturbance = cfg.plant.disturbance
    disturbed = bool(disturbance.active()) if hasattr(disturbance, "active") else True
    periods = cfg.periods()
    log = np.empty((periods, _core.log_columns))
    extra = np.empty((periods, len(EXTRA_COLUMNS)))
    state = robot.state()
    sensors = None if cfg.sensors.ideal() else _core.SensorModel(cfg.sensors, T)
    if sensors is not None:  # as Simulation::reset: the controller starts from what it would see
        sensors.reset(state)
        first = np.asarray(sensors.measure(0, state, np.zeros(2)))
        sensors.reset(state)
        ctrl.reset(first if np.all(np.isfinite(first)) else state)
    else:
        ctrl.reset(state)
    motors = _Motors(cfg.plant.actuator, robot) if cfg.plant.actuator.active() else None
    with _engine_warnings() as messages:
        faults = _loop(robot, ctrl, trajectory, disturbance if disturbed else None, periods, T, n, log, extra,
                       messages, planner, _EngineGuard(robot, T), sensors, motors)
    run = _core.RecordedRun(cfg, ctrl.name, log, faults, list(EXTRA_COLUMNS), list(EXTRA_UNITS), extra,
                            engine=engine_name())
    result = SimulationResult(run)
    result.warnings = found
    if planner is not None:
        from ..nmpc import _summary

        result.solver = _summary(planner.driver.plans, planner.driver.held_periods)
        result.solve_seconds = np.array([p.seconds for p in planner.driver.plans])
    return result


class _Planner:
    """A controller planned in Python (the NMPC): its driver asked each period with the reference and the
    engine's state, as backstep.simulate's ScenarioRun.drive asks it on the plant."""

    def __init__(self, cfg: _core.ScenarioConfig, ctrl: _core.ExternalCommandController, trajectory) -> None:
        from ..nmpc import NmpcDriver, NmpcSolver

        if not hasattr(ctrl, "set_command"):
            raise ValueError(f"{cfg.name}: nmpc wrapped in a pose filter, latency compensation or watchdog is not "
                             "supported by the engine loop; run it on the plant with backstep.simulate")
        self.ctrl, self.reference, self.time = ctrl, trajectory.sample, 0.0
        settings = cfg.controller.nmpc
        if settings.periods_per_solve(cfg.control_period) == 0:
            raise ValueError(f"controller.nmpc.step = {settings.step:g}: expected a whole multiple of "
                             f"simulation.control_period = {cfg.control_period:g}")
        self.driver = NmpcDriver(self, NmpcSolver(settings, cfg.controller.backstepping.limits))

    def set_command(self, t: float, ref, state: np.ndarray) -> None:
        self.time = t
        command = self.driver.plan(ref, state)
        if command is None:
            self.ctrl.set_command(self.ctrl.command, held=True)
        else:
            self.ctrl.set_command(np.asarray(command, dtype=float))


def _planner(cfg: _core.ScenarioConfig, ctrl, trajectory) -> Optional[_Planner]:
    """The Python planner of an external-command controller (nmpc), or None for the core's own."""
    return _Planner(cfg, ctrl, trajectory) if ctrl.name in _core.external_command_types() else None


class _Motors:
    """plant.actuator between the command and the engine's actuators, as the plant's motors
    (plant.hpp): the first-order lag T_a dtau_a/dt + tau_a = tau_c solved exactly over each engine
    step (the step applies its mean), then the DC torque-speed limit at the engine's wheel speeds."""

    def __init__(self, params, robot: EngineRobot) -> None:
        self.params, self.robot = params, robot
        self.lag = np.zeros(2)  # tau_a [N m], from rest

    def _limited(self, torque: np.ndarray) -> np.ndarray:
        speeds = self.robot.wheel_speeds()
        return np.array([self.params.limit(float(torque[i]), float(speeds[i])) for i in (0, 1)])

    def applied(self) -> np.ndarray:
        """The torque the motors apply now (the lag's, limited at the wheels' speed)."""
        return self._limited(self.lag)

    def advance(self, command: np.ndarray, h: float) -> np.ndarray:
        """The torque to apply over the next engine step of h [s] with `command` held; the lag moves on."""
        Ta = self.params.time_constant
        if Ta > 0:
            decay = math.exp(-h / Ta)
            mean = command + (self.lag - command) * (Ta / h) * (1.0 - decay)
            self.lag = command + (self.lag - command) * decay
        else:
            mean = self.lag = np.array(command, dtype=float)
        return self._limited(mean)


def _loop(robot: EngineRobot, ctrl, trajectory, disturbance, periods: int, T: float, n: int, log: np.ndarray,
          extra: np.ndarray, messages: Sequence[str], planner: Optional[_Planner], guard: "_EngineGuard",
          sensors=None, motors: Optional[_Motors] = None) -> int:
    """Fill log and extra; the number of faulted steps. An EngineError carries the rows before it."""
    h = robot.timestep
    zero = np.zeros(2)
    faults = 0
    state = robot.state()
    angles, change = robot.wheel_angles(), np.zeros(2)
    for k in range(periods):
        t = k * T
        try:
            guard.check(t, state, robot.extras())
        except EngineError as e:
            e.rows = dict(zip([*_core.log_column_names, *EXTRA_COLUMNS], np.hstack([log[:k], extra[:k]]).T))
            raise
        ref = trajectory.sample(t)
        measured = state if sensors is None else np.asarray(sensors.measure(k, state, change))
        if planner is not None and np.all(np.isfinite(measured)):
            planner.set_command(t, ref, measured)
        out = ctrl.step(ref, measured, T)
        torque = out.torque
        if _core.is_fault(out.status):
            torque = zero
            faults += 1
        applied = robot.delivered(torque if motors is None else motors.applied())
        log[k] = _row(t, state, measured, ref, out, torque, applied)
        extra[k] = guard.extras
        if disturbance is not None or motors is not None:
            noise = disturbance.noise_at(k) if disturbance is not None and hasattr(disturbance, "noise_at") else 0.0
            for i in range(n):
                held = (torque if motors is None else motors.advance(torque, h)) + noise
                robot.apply_torque(held + disturbance.at(t + i * h) if disturbance is not None else held)
                robot.step()
        else:
            robot.apply_torque(torque)
            robot.step(n)
        try:
            _check_engine(robot, t + T, messages)
        except EngineError as e:
            e.rows = dict(zip([*_core.log_column_names, *EXTRA_COLUMNS], np.hstack([log[:k + 1], extra[:k + 1]]).T))
            raise
        state = robot.state()
        now = robot.wheel_angles()  # the encoders' count over the period, for the sensors
        change, angles = now - angles, now
    return faults


def _row(t: float, state: np.ndarray, measured: np.ndarray, ref, out, torque: np.ndarray, applied: np.ndarray) -> list:
    """One LogRow, by column name (the core's order, whatever it is): `measured` what the controller
    saw, `applied` what the motors and the engine's actuators deliver of `torque`."""
    e, c, g, ev = out.error, out.command, out.gains, out.velocity_error
    value = {"t": t, "x": state[0], "y": state[1], "theta": state[2], "x_r": ref.pose[0], "y_r": ref.pose[1],
             "theta_r": ref.pose[2], "v_r": ref.v, "omega_r": ref.omega, "e_x": e[0], "e_y": e[1], "e_theta": e[2],
             "v": state[3], "omega": state[4], "v_c": c[0], "omega_c": c[1], "tau_r": torque[0], "tau_l": torque[1],
             "k_x": g[0], "k_y": g[1], "k_theta": g[2], "e_v": ev[0], "e_omega": ev[1], "status": int(out.status),
             "x_m": measured[0], "y_m": measured[1], "theta_m": measured[2], "v_m": measured[3],
             "omega_m": measured[4],
             "tau_r_applied": applied[0], "tau_l_applied": applied[1]}
    try:
        return [value[name] for name in _core.log_column_names]
    except KeyError as missing:
        raise RuntimeError(f"backstep.mujoco fills no log column {missing}: teach mujoco/loop.py's _row") from None


_DIVERGED = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)


@contextmanager
def _engine_warnings() -> Iterator[List[str]]:
    """MuJoCo's warnings into a list while the loop runs (instead of stdout and a MUJOCO_LOG.TXT in
    the working directory); the loop turns the ones that matter into an error."""
    messages: List[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


def _check_engine(robot: EngineRobot, t: float, messages: Sequence[str]) -> None:
    # MuJoCo resets its data on a diverged state and warns: that would be a silent jump.
    d = robot.data
    if any(d.warning[int(w)].number for w in _DIVERGED):
        said = f" ({messages[-1]})" if messages else ""
        raise EngineError(f"{robot.source}: the engine diverged before t = {t:.4g} s{said}: a wheel skidding over "
                          f"its traction limit, or too long a mujoco.timestep", "diverged", t)
    for name in ("qpos", "qvel", "qacc"):
        if not np.all(np.isfinite(getattr(d, name))):
            raise EngineError(f"{robot.source}: the engine's {name} is not finite before t = {t:.4g} s: "
                              f"too long a mujoco.timestep, or a model the engine cannot integrate", "non-finite", t)


class _EngineGuard:
    """The checks of each period's engine state: finite, on its wheels, both wheels on the floor
    (a wheel may leave it for less than AIRBORNE_SECONDS). `extras` keeps the last period's EXTRA_COLUMNS."""

    def __init__(self, robot: EngineRobot, period: float) -> None:
        self.robot, self.period = robot, period
        self.unloaded = [0, 0]  # periods each wheel has carried no load in a row
        self.extras = np.zeros(len(EXTRA_COLUMNS))

    def check(self, t: float, state: np.ndarray, extras: np.ndarray) -> None:
        src = self.robot.source
        if not (np.all(np.isfinite(state)) and np.all(np.isfinite(extras))):
            bad = [n for n, v in zip(("x", "y", "theta", "v", "omega", *EXTRA_COLUMNS), [*state, *extras])
                   if not math.isfinite(v)]
            raise EngineError(f"{src}: the engine's {', '.join(bad)} not finite at t = {t:.4g} s", "non-finite", t)
        pitch, roll = extras[EXTRA_COLUMNS.index("pitch")], extras[EXTRA_COLUMNS.index("roll")]
        if max(abs(pitch), abs(roll)) > TUMBLE_ANGLE:
            raise EngineError(f"{src}: the robot tumbled at t = {t:.4g} s (pitch {math.degrees(pitch):.1f} deg, roll "
                              f"{math.degrees(roll):.1f} deg, beyond {math.degrees(TUMBLE_ANGLE):.0f}): it is no "
                              f"longer on its wheels, the planar model's premise", "tumbled", t)
        limit = max(1, int(round(AIRBORNE_SECONDS / self.period)))
        for k, side in enumerate(("right", "left")):
            loaded = extras[EXTRA_COLUMNS.index(f"normal_{side[0]}")] > 0.0
            self.unloaded[k] = 0 if loaded else self.unloaded[k] + 1
            if self.unloaded[k] >= limit:
                raise EngineError(f"{src}: the {side} wheel has carried no load since t = "
                                  f"{t - (limit - 1) * self.period:.4g} s (at t = {t:.4g} s): it left the floor, "
                                  f"which the planar model cannot follow", "airborne", t)
        self.extras = extras


def simulate(scenario: ScenarioLike, controller: Optional[str] = "fixed", overrides: Overrides = None, *,
             model: Optional[ModelPath] = None, right_wheel: str = RIGHT_WHEEL, left_wheel: str = LEFT_WHEEL,
             base: str = BASE_BODY, geometry: Optional[Geometry] = None,
             contact_time_constant: Optional[float] = None, on_mismatch: str = "refuse") -> SimulationResult:
    """backstep.simulate with MuJoCo in the plant's place; returns the same SimulationResult.

    scenario, controller, overrides: as backstep.simulate. model: an MJCF file (default: generated
    from the scenario's plant); right_wheel, left_wheel: its wheel joints or actuators; base: its
    base body. The log has the core's columns plus EXTRA_COLUMNS (slip_r, slip_l, pitch, roll,
    normal_r, normal_l, normal_other). geometry, contact_time_constant: of the generated model
    (model.generate_mjcf). on_mismatch: as run_loop ("refuse" a model with supports or actuators
    the planar model does not have, or "warn"). Raises ConfigError / ModelError (ValueErrors) for
    bad input, EngineError when the engine cannot carry the run on.
    """
    cfg = scenario_config(scenario, overrides)
    robot = make_robot(cfg, model, right_wheel=right_wheel, left_wheel=left_wheel, base=base, geometry=geometry,
                       contact_time_constant=contact_time_constant)
    return run_loop(cfg, robot, controller, on_mismatch=on_mismatch)


@dataclass
class OpenLoop:
    """The same torques on the engine and on the plant: t [s], states [x, y, theta, v, omega] (rows
    at t_k), the relative differences of v and omega (max |difference| / max |plant's|)."""

    t: np.ndarray
    engine: np.ndarray
    plant: np.ndarray
    timestep: float

    @property
    def v_error(self) -> float:
        return float(np.max(np.abs(self.engine[:, 3] - self.plant[:, 3])) / np.max(np.abs(self.plant[:, 3])))

    @property
    def omega_error(self) -> float:
        return float(np.max(np.abs(self.engine[:, 4] - self.plant[:, 4])) / np.max(np.abs(self.plant[:, 4])))


def open_loop(scenario: ScenarioLike, torque: Callable[[float], Sequence[float]], *, timestep: Optional[float] = None,
              overrides: Overrides = None, geometry: Optional[Geometry] = None) -> OpenLoop:
    """Drive the generated model and the scenario's plant (backstep.Plant, its RK4 at
    simulation.substeps per period) with the same torque(t_k) held over each control period,
    from the scenario's initial state, for its duration. timestep: the engine's (default the
    scenario's mujoco.timestep)."""
    cfg = scenario_config(scenario, overrides)
    if timestep is not None:
        cfg.mujoco.timestep = float(timestep)
    robot = make_robot(cfg, geometry=geometry)
    T, n = cfg.control_period, _steps_per_period(cfg, robot.timestep, robot.source)
    robot.reset(cfg.initial_pose, cfg.initial_velocity)
    plant = _core.Plant(_core.plant_params(cfg))
    disturbance = cfg.plant.disturbance
    x = np.array([*cfg.initial_pose, *cfg.initial_velocity], dtype=float)
    periods = cfg.periods()
    ts, engine, planar = np.arange(periods) * T, np.empty((periods, 5)), np.empty((periods, 5))
    with _engine_warnings() as messages:
        for k, t in enumerate(ts):
            engine[k], planar[k] = robot.state(), x
            tau = np.asarray(torque(float(t)), dtype=float)
            for i in range(n):
                robot.apply_torque(tau + disturbance.at(t + i * robot.timestep))
                robot.step()
            _check_engine(robot, t + T, messages)
            x, status = plant.step(x, tau, float(t), T, cfg.substeps)
            if status != _core.Status.ok:
                raise RuntimeError(f"plant.step at t = {t:g} s: {status}")
    return OpenLoop(ts, engine, planar, robot.timestep)
