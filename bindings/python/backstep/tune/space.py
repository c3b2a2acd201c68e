"""The tuning file (SPACE.yaml): what is tuned, within which bounds, on which runs, for which objective.

    controller: fixed                          # the controller whose parameters are tuned
    parameters:                                # scenario key -> its range
      controller.gains.k_x: {low: 0.2, high: 5, log: true}
      controller.gains.k_y: {low: 2, high: 400, log: true}
      controller.gains.k_theta: {damping: [1.0, 3.0]}   # K_theta = 2 zeta sqrt(K_y), zeta in [1, 3]
      controller.wheel_pd.kp: {low: 1, high: 10, log: true}
    guards: {min_damping: 1.0, wheel_margin: 1.5}       # optional (these are the defaults)
    runs:                                      # the perturbed runs every trial is scored on
      sweep: ../sweeps/robustness.yaml         # its categories (relative to this file)
      categories: [initial_pose, mass]         # optional: a subset (default: all)
      samples: 2                               # optional: draws per grid point, for every category
      seed: 1                                  # optional: the run set's seed (default: the sweep's)
    objective: {mode: iae, min_success: 0.9, max_saturation: 0.05}  # or {mode: pareto, weights: [1, 0.01]}
    start: {paper: {controller.gains.k_y: 55, controller.gains.k_theta: 15}}   # optional: trials run first

Every problem is one :class:`backstep.ConfigError` ``FILE:LINE: KEY: what was expected``, as the sweep
file's (the same YAML reader, ``backstep.sweep.yaml_lines``).

The guard rails (docs/guide/tuning.md derives them):

- **positive gains**: every Kanayama gain (``controller.gains.*``, the adaptive bounds), the wheel loop's
  K_P and every ``log: true`` parameter has ``low > 0`` (Kanayama's Lyapunov function needs K > 0,
  docs/theory.md 5.1); every other range ``low >= 0`` unless the scenario loader takes a negative value;
- **the damping floor** K_theta >= 2 zeta_min sqrt(K_y) (docs/theory.md 5.1 and 7.3, the adaptive
  tuner's own projection): K_theta is tuned as ``damping: [zeta_lo, zeta_hi]`` with ``zeta_lo >=
  min_damping``, or, given as a plain range next to K_y, the whole box must satisfy it;
- **the wheel loop's margin under the delay**: the PD wheel-speed loop, linearised on the nominal robot's
  two wheel modes (both wheels together, and against each other), with the measurement delay of the
  scenarios (``guards.delay`` to set another), keeps a gain margin of ``wheel_margin`` (:func:`wheel_margin`);
  checked over a grid of the (K_P, K_D) box when the file is loaded and for every trial.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Dict, List, NoReturn, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from ..sweep.file_errors import Reader as _Reader
from ..sweep.file_errors import raise_at as _raise
from ..sweep.file_errors import show as _show
from ..sweep.yaml_lines import KeyPath, Lines, YamlError, load_with_lines

__all__ = ["Space", "Param", "RunSpec", "Objective", "load_space", "wheel_margin", "wheel_modes", "DAMPING_KEY",
           "K_Y_KEY", "KP_KEY", "KD_KEY"]

K_Y_KEY = "controller.gains.k_y"
DAMPING_KEY = "controller.gains.k_theta"
KP_KEY = "controller.wheel_pd.kp"
KD_KEY = "controller.wheel_pd.kd"
_POSITIVE = ("controller.gains.", "controller.adaptive.k_min.", "controller.adaptive.k_max.", KP_KEY,
             "controller.computed_torque.k4", "controller.nn_computed_torque.k4")
_MAX_FILE_CHARS = 1 << 20


@dataclass(frozen=True)
class Param:
    """One tuned parameter: ``key`` in [low, high] (log scale or not), or K_theta through its damping ratio."""

    key: str
    low: float
    high: float
    log: bool
    damping: bool = False  # low/high are zeta; K_theta = 2 zeta sqrt(K_y)
    line: int = 0

    @property
    def name(self) -> str:
        """The name Optuna knows it by."""
        return f"zeta({self.key})" if self.damping else self.key


@dataclass(frozen=True)
class RunSpec:
    sweep: str  # absolute path of the sweep file whose categories make the run set
    categories: Optional[Tuple[str, ...]]  # None: all
    samples: Optional[int]  # None: each category's own
    seed: Optional[int]  # None: the sweep's


@dataclass(frozen=True)
class Objective:
    mode: str = "iae"  # iae | pareto
    min_success: float = 0.9  # the robustness score's floor (the mean of the category success rates)
    max_saturation: float = 0.05  # ceiling of the mean saturated fraction of the periods
    weights: Tuple[float, float] = (1.0, 0.0)  # pareto: the best is min w0 IAE + w1 effort on the front

    @property
    def directions(self) -> List[str]:
        return ["minimize"] if self.mode == "iae" else ["minimize", "minimize"]


@dataclass
class Space:
    path: str
    controller: str
    params: List[Param]
    min_damping: float
    margin: float
    delay: Optional[float]  # [s]; None: the scenarios'
    runs: RunSpec
    objective: Objective
    start: Dict[str, Dict[str, float]]
    lines: Lines = field(repr=False, default_factory=dict)
    text: str = field(repr=False, default="")

    def fail(self, key: KeyPath, message: str) -> NoReturn:
        _raise(self.path, self.lines, key, message)

    def param(self, key: str) -> Optional[Param]:
        return next((p for p in self.params if p.key == key), None)

    def gains(self, values: Mapping[str, float]) -> Dict[str, float]:
        """Scenario overrides from Optuna's parameter values (K_theta from its damping ratio)."""
        out = {p.key: float(values[p.name]) for p in self.params if not p.damping}
        for p in self.params:
            if p.damping:
                out[p.key] = 2.0 * float(values[p.name]) * math.sqrt(out[K_Y_KEY])
        return {p.key: out[p.key] for p in self.params}

    def values(self, gains: Mapping[str, float]) -> Dict[str, float]:
        """The inverse of gains(): Optuna's parameter values of a set of overrides (for start points)."""
        out = {}
        for p in self.params:
            v = float(gains[p.key])
            out[p.name] = v / (2.0 * math.sqrt(float(gains[K_Y_KEY]))) if p.damping else v
        return out


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


# -- the wheel loop's margin ---------------------------------------------------------------------------------

def wheel_modes(robot: Any) -> Tuple[float, float]:
    """The two inertias [kg m^2] one wheel's torque sees on the nominal robot: both wheels together
    (M_v R^2/2) and against each other (M_omega R^2 / 2L^2), the eigenvalues of T^-T M_bar T^-1."""
    m = np.asarray(_core.ReducedDynamics(robot).mass_matrix())
    r, half = float(robot.wheel_radius), float(robot.half_track)
    t = np.array([[1.0, half], [1.0, -half]]) / r
    ti = np.linalg.inv(t)
    w = np.linalg.eigvalsh(ti.T @ m @ ti)
    return float(w[1]), float(w[0])


def _radius(inertia: float, kp: float, kd: float, tf: float, period: float, delay_periods: int,
            scale: float) -> float:
    a = scale * period / inertia
    loop = np.polymul(np.polymul([1.0, -1.0], [1.0] + [0.0] * delay_periods), [tf + period, -tf])
    pd = a * np.polyadd(kp * np.array([tf + period, -tf]), kd * np.array([1.0, -1.0]))
    return float(np.max(np.abs(np.roots(np.polyadd(loop, pd)))))


def wheel_margin(robot: Any, kp: float, kd: float, tf: float, period: float, delay: float) -> float:
    """The gain margin of the PD wheel-speed loop: the factor its gain can grow by before a pole of

        (z - 1) z^d ((T_f + T) z - T_f) + (T / J) [K_P ((T_f + T) z - T_f) + K_D (z - 1)] = 0

    leaves the unit circle, for the worse of the two wheel modes J (:func:`wheel_modes`); d is the
    measurement delay in periods (the torque held over a period on an inertia, the derivative filtered by
    backward Euler as wheel_pd.hpp does). 0 when the loop is unstable as it is."""
    d = int(round(delay / period))
    worst = math.inf
    for inertia in wheel_modes(robot):
        if _radius(inertia, kp, kd, tf, period, d, 1.0) >= 1.0:
            return 0.0
        lo, hi = 1.0, 2.0
        while _radius(inertia, kp, kd, tf, period, d, hi) < 1.0 and hi < 1e6:
            lo, hi = hi, hi * 2.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _radius(inertia, kp, kd, tf, period, d, mid) < 1.0 else (lo, mid)
        worst = min(worst, lo)
    return worst


# -- the file -------------------------------------------------------------------------------------------------

def _param(r: _Reader, key: str, value: Any, k: KeyPath) -> Param:
    line = r.lines.get(k, 0)
    if not isinstance(key, str) or not key.startswith(("controller.", "plant.", "sensors.")) and "." not in key:
        r.fail(k, "expected a scenario key such as controller.gains.k_y (see `backstep keys`)")
    if isinstance(value, Mapping) and "damping" in value:
        v = r.mapping(value, k, ("damping",))
        if key != DAMPING_KEY:
            r.fail(k + ("damping",), f"only {DAMPING_KEY} is tuned through its damping ratio")
        z = v["damping"]
        if not isinstance(z, list) or len(z) != 2 or not all(_number(x) for x in z):
            r.fail(k + ("damping",), f"expected [zeta_low, zeta_high], got {_show(z)}")
        if not 0 < z[0] < z[1]:
            r.fail(k + ("damping",), f"= {z}: expected 0 < zeta_low < zeta_high")
        return Param(key, float(z[0]), float(z[1]), False, True, line)
    v = r.mapping(value, k, ("low", "high", "log"), required=("low", "high"))
    low = r.number(v["low"], k + ("low",), "a finite number")
    high = r.number(v["high"], k + ("high",), "a finite number")
    log = v.get("log", False)
    if not isinstance(log, bool):
        r.fail(k + ("log",), f"expected true or false, got {_show(log)}")
    if not low < high:
        r.fail(k + ("high",), f"= {high!r}: expected high > low ({low!r})")
    if (log or key.startswith(_POSITIVE)) and not low > 0:
        why = "a log-scale range" if log else "a gain (Kanayama's V needs K > 0, docs/theory.md 5.1)"
        r.fail(k + ("low",), f"= {low!r}: expected low > 0 for {why}")
    return Param(key, low, high, log, False, line)


def _check_keys(r: _Reader, params: List[Param], controller: str, scenario: str) -> None:
    """Each parameter at both ends through the scenario loader: an unknown key or a value it refuses."""
    from ..simulate import load_scenario

    for p in params:
        if p.damping:
            continue
        for end, value in (("low", p.low), ("high", p.high)):
            try:
                load_scenario(scenario, {"controller.type": controller, p.key: value})
            except (_core.ConfigError, ValueError) as e:
                detail = str(e).split(": ", 1)[-1] if str(e).startswith("overrides") else str(e)
                r.fail(("parameters", p.key, end), f"the scenario loader refuses {p.key} = {value!r}: {detail}")


def _check_damping(r: _Reader, params: List[Param], zeta_min: float, nominal: Mapping[str, float]) -> None:
    kt = next((p for p in params if p.key == DAMPING_KEY), None)
    if kt is None:
        return
    if kt.damping:
        if kt.low < zeta_min - 1e-12:
            r.fail(("parameters", kt.key, "damping", 0), f"= {kt.low!r}: below the damping floor zeta_min = "
                                                          f"{zeta_min:g} (guards.min_damping)")
        if not any(p.key == K_Y_KEY for p in params):
            r.fail(("parameters", kt.key, "damping"), f"the damping form needs {K_Y_KEY} among the parameters")
        return
    ky = next((p for p in params if p.key == K_Y_KEY), None)
    ky_high = ky.high if ky is not None else float(nominal[K_Y_KEY])
    if kt.low < 2.0 * zeta_min * math.sqrt(ky_high) - 1e-12:
        r.fail(("parameters", kt.key, "low"),
               f"= {kt.low!r}: the box breaks the damping floor K_theta >= 2 zeta_min sqrt(K_y) = "
               f"{2 * zeta_min * math.sqrt(ky_high):.4g} at K_y = {ky_high:g} (zeta_min = {zeta_min:g}); tune "
               f"K_theta as {{damping: [{zeta_min:g}, 3]}} instead")


def _check_wheel(r: _Reader, params: List[Param], scenario_cfg: Any, margin: float, delay: float) -> None:
    kp = next((p for p in params if p.key == KP_KEY), None)
    kd = next((p for p in params if p.key == KD_KEY), None)
    wp = scenario_cfg.controller.backstepping.wheel_pd
    kps = _axis(kp) if kp else [float(np.max(wp.kp))]
    kds = _axis(kd) if kd else [float(np.max(wp.kd))]
    worst = (math.inf, 0.0, 0.0)
    for a in kps:
        for b in kds:
            g = wheel_margin(scenario_cfg.robot, a, b, float(wp.derivative_filter), float(scenario_cfg.control_period),
                             delay)
            worst = min(worst, (g, a, b))
    if worst[0] < margin:
        where = ("parameters", KP_KEY, "high") if kp else (("parameters", KD_KEY, "high") if kd else ("guards",))
        r.fail(where, f"the wheel loop's gain margin is {worst[0]:.3g} at K_P = {worst[1]:.4g}, K_D = "
                      f"{worst[2]:.4g} with a {delay * 1000:g} ms measurement delay, below guards.wheel_margin = "
                      f"{margin:g}: lower the K_P (K_D) range (docs/guide/tuning.md)")


def _axis(p: Param) -> List[float]:
    if p.low <= 0:
        return [float(x) for x in np.linspace(p.low, p.high, 7)]
    return [float(x) for x in np.geomspace(p.low, p.high, 7)]


def load_space(path: "str | os.PathLike[str]", scenarios: Sequence[str], controller: Optional[str] = None,
               overrides: Optional[Mapping[str, Any]] = None) -> Space:
    """Read and check a tuning file against the scenarios it tunes for (the first one's robot, timing and
    wheel loop are the guard rails' nominal values; `overrides` apply to them first, as to every run).
    `controller` replaces the file's. Raises backstep.ConfigError ``FILE:LINE: KEY: message``."""
    from ..simulate import load_scenario

    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read(_MAX_FILE_CHARS + 1)
    except OSError as e:
        _raise(path, {}, (), f"cannot read the tuning file: {e.strerror}")
    except UnicodeDecodeError:
        _raise(path, {}, (), "not a text file (UTF-8)")
    if len(text) > _MAX_FILE_CHARS:
        _raise(path, {}, (), "more than 1 MiB: not a tuning file")
    try:
        data, lines = load_with_lines(text)
    except YamlError as e:
        _raise(path, {e.key: e.line} if e.line else {}, e.key, str(e))
    r = _Reader(path, lines)
    if data is None:
        r.fail((), "empty tuning file; expected a map with controller, parameters, runs")
    data = r.mapping(data, (), ("controller", "parameters", "guards", "runs", "objective", "start", "title"),
                     required=("parameters", "runs"))
    types = list(_core.controller_types())
    ctrl = controller or data.get("controller", "fixed")
    if ctrl not in types or ctrl in _core.external_command_types():
        r.fail(("controller",), f"{ctrl!r}: expected one of {', '.join(t for t in types)}")
    pv = data["parameters"]
    if not isinstance(pv, Mapping) or not pv:
        r.fail(("parameters",), f"expected a map scenario key: {{low, high, log}}, got {_show(pv)}")
    params = [_param(r, k, v, ("parameters", k)) for k, v in pv.items()]

    g = r.mapping(data.get("guards") or {}, ("guards",), ("min_damping", "wheel_margin", "delay"))
    zeta_min = r.number(g.get("min_damping", 1.0), ("guards", "min_damping"), "a damping ratio >= 0",
                        lambda x: x >= 0)
    margin = r.number(g.get("wheel_margin", 1.5), ("guards", "wheel_margin"), "a gain margin >= 1",
                      lambda x: x >= 1)
    delay = None if g.get("delay") is None else r.number(g["delay"], ("guards", "delay"), "a delay >= 0 [s]",
                                                         lambda x: x >= 0)

    rv = r.mapping(data["runs"], ("runs",), ("sweep", "categories", "samples", "seed"), required=("sweep",))
    if not isinstance(rv["sweep"], str):
        r.fail(("runs", "sweep"), f"expected a sweep file path, got {_show(rv['sweep'])}")
    sweep = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), rv["sweep"]))
    if not os.path.isfile(sweep):
        r.fail(("runs", "sweep"), f"{rv['sweep']}: no such sweep file (looked for {sweep})")
    cats = rv.get("categories")
    if cats is not None and (not isinstance(cats, list) or not cats or not all(isinstance(c, str) for c in cats)):
        r.fail(("runs", "categories"), f"expected a list of the sweep's category names, got {_show(cats)}")
    samples = rv.get("samples")
    if samples is not None:
        samples = int(r.number(samples, ("runs", "samples"), "draws per grid point >= 1 (an integer)",
                               lambda x: x >= 1 and x == int(x)))
    seed = rv.get("seed")
    if seed is not None:
        seed = int(r.number(seed, ("runs", "seed"), "a seed in [0, 2^63)", lambda x: 0 <= x < 2 ** 63 and x == int(x)))
    runs = RunSpec(sweep, tuple(cats) if cats else None, samples, seed)

    ov = r.mapping(data.get("objective") or {}, ("objective",),
                   ("mode", "min_success", "max_saturation", "weights"))
    mode = ov.get("mode", "iae")
    if mode not in ("iae", "pareto"):
        r.fail(("objective", "mode"), f"{mode!r}: expected iae (mean IAE under the floors) or pareto (IAE and "
                                      f"effort)")
    min_success = r.number(ov.get("min_success", 0.9), ("objective", "min_success"), "a fraction in [0, 1]",
                           lambda x: 0 <= x <= 1)
    max_sat = r.number(ov.get("max_saturation", 0.05), ("objective", "max_saturation"), "a fraction in [0, 1]",
                       lambda x: 0 <= x <= 1)
    w = ov.get("weights", [1.0, 0.0])
    if not isinstance(w, list) or len(w) != 2 or not all(_number(x) and x >= 0 for x in w) or sum(w) <= 0:
        r.fail(("objective", "weights"), f"expected [w_iae, w_effort], both >= 0, not both 0, got {_show(w)}")
    objective = Objective(mode, min_success, max_sat, (float(w[0]), float(w[1])))

    if not scenarios:
        r.fail((), "no scenario to tune for")
    try:
        nominal_cfg = load_scenario(scenarios[0], {**(overrides or {}), "controller.type": ctrl})
    except (_core.ConfigError, ValueError) as e:
        r.fail((), f"{scenarios[0]}: {e}")
    _check_keys(r, params, ctrl, scenarios[0])
    bs = nominal_cfg.controller.backstepping
    nominal = {K_Y_KEY: float(bs.gains.k_y)}
    _check_damping(r, params, zeta_min, nominal)
    if ctrl not in ("pure-pursuit",):  # every other core controller closes the PD wheel loop
        if ctrl in ("fixed", "adaptive-exact", "adaptive-nn") or any(p.key in (KP_KEY, KD_KEY) for p in params):
            _check_wheel(r, params, nominal_cfg, margin,
                         float(nominal_cfg.sensors.delay) if delay is None else delay)

    start: Dict[str, Dict[str, float]] = {}
    sv = data.get("start") or {}
    if not isinstance(sv, Mapping):
        r.fail(("start",), f"expected a map name: {{scenario key: value}}, got {_show(sv)}")
    for name, point in sv.items():
        k = ("start", name)
        if not isinstance(point, Mapping):
            r.fail(k, f"expected a map scenario key: value, got {_show(point)}")
        pt: Dict[str, float] = {}
        for p in params:
            v = point.get(p.key)
            if v is None:
                v = _nominal(nominal_cfg, p.key)
            if v is None:
                r.fail(k, f"missing {p.key} (it has no default this file can read)")
            pt[p.key] = r.number(v, k + (p.key,), "a number")
        for key in point:
            if key not in pt:
                r.fail(k + (key,), f"not a tuned parameter; expected some of {', '.join(p.key for p in params)}")
        start[str(name)] = pt
    return Space(os.path.abspath(path), ctrl, params, zeta_min, margin, delay, runs, objective, start, lines, text)


def _nominal(cfg: Any, key: str) -> Optional[float]:
    """The scenario's value of a tuned key, for the ones a start point may leave out."""
    bs = cfg.controller.backstepping
    table = {"controller.gains.k_x": lambda: bs.gains.k_x, "controller.gains.k_y": lambda: bs.gains.k_y,
             "controller.gains.k_theta": lambda: bs.gains.k_theta,
             KP_KEY: lambda: float(np.max(bs.wheel_pd.kp)), KD_KEY: lambda: float(np.max(bs.wheel_pd.kd))}
    f = table.get(key)
    return float(f()) if f else None
