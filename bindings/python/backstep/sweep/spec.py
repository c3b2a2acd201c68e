"""The sweep file: what a robustness sweep runs, checked as it is read.

A sweep file (YAML; the reference is config/sweeps/README.md) names

- ``scenarios``: base scenario files, ``label: path`` (relative to the sweep file);
- ``controllers``: ``all``, a list of controller types, or ``label: {type, overrides}``;
- ``categories``: each maps its parameters (a grid or a seeded distribution
  each) to scenario overrides, e.g. ``plant.mass_scale: scale``;
- ``success``: the criterion a run must meet;
- ``seed``, and optionally ``overrides`` (for every run), ``batch``, ``title``.

Every problem is one :class:`backstep.ConfigError` ``FILE:LINE: KEY: what was
expected`` and nothing is half-loaded. The number of runs is counted from the
grids' lengths, the samples, the scenarios and the controllers before anything
is built: a sweep of more than ``max_runs`` runs (default :data:`MAX_RUNS`,
``--max-runs``) is refused with its count and the memory its plan would take.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Dict, List, NoReturn, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from .expressions import Expression, ExpressionError
from .file_errors import Reader
from .file_errors import closest as _closest
from .file_errors import raise_at as _raise
from .file_errors import show as _show
from .file_errors import where as _where
from .yaml_lines import KeyPath, Lines, YamlError, load_with_lines

__all__ = ["SweepSpec", "Category", "Parameter", "Criterion", "ControllerSpec", "ScenarioSpec", "load_sweep",
           "evaluate", "ROBOT_FIELDS", "base_names", "DISTRIBUTIONS", "MAX_RUNS", "PLAN_BYTES_PER_RUN",
           "check_run_count"]

MAX_RUNS = 1_000_000  # runs a sweep may have unless --max-runs raises it
MAX_FILE_CHARS = 16 << 20  # a sweep file's length (the YAML loader's cap of 100 000 values comes after)
# What a planned run holds in memory (its overrides, columns and JSON, make_plan's peak over the default study's
# 11 988 runs, measured with tracemalloc: tools/hostile-sweeps.py --plan-bytes): the estimate a refusal prints.
PLAN_BYTES_PER_RUN = 1_100

ROBOT_FIELDS = ("chassis_mass", "chassis_inertia", "wheel_mass", "wheel_spin_inertia", "wheel_diameter_inertia",
                "wheel_radius", "half_track", "com_offset")

# Names an expression may read besides the category's parameters (values: plan.base_environment).
def base_names() -> Tuple[str, ...]:
    return (("ref.x", "ref.y", "ref.theta", "ref.v", "ref.omega", "start.x", "start.y", "start.theta",
             "duration", "control_period", "seed", "case") +
            tuple(f"robot.{f}" for f in ROBOT_FIELDS) + tuple(f"plant.{f}" for f in ROBOT_FIELDS))


_RESERVED_ROOTS = {"ref", "start", "robot", "plant", "duration", "control_period", "seed", "case", "pi", "e"}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_LABEL = re.compile(r"^[A-Za-z0-9_.+-]+$")

# kind -> (number of arguments, what they are)
DISTRIBUTIONS = {
    "uniform": (2, "[low, high]"),
    "loguniform": (2, "[low, high], 0 < low < high"),
    "normal": (2, "[mean, standard deviation]"),
    "integers": (2, "[low, high], integers, both included"),
    "choice": (None, "a list of numbers, each equally likely"),
}
_GRIDS = {"grid": "a list of numbers", "linspace": "[start, stop, count]"}


@dataclass(frozen=True)
class Parameter:
    """One parameter of a category: a grid (every value is run) or a distribution (drawn per run)."""

    name: str
    kind: str  # grid | uniform | loguniform | normal | integers | choice
    args: Tuple[float, ...]

    @property
    def is_grid(self) -> bool:
        return self.kind == "grid"

    def draw(self, rng: np.random.Generator) -> float:
        a = self.args
        if self.kind == "uniform":
            return float(rng.uniform(a[0], a[1]))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(a[0]), math.log(a[1]))))
        if self.kind == "normal":
            return float(rng.normal(a[0], a[1]))
        if self.kind == "integers":
            return float(rng.integers(int(a[0]), int(a[1]), endpoint=True))
        if self.kind == "choice":
            return float(a[int(rng.integers(len(a)))])
        raise AssertionError(self.kind)

    def describe(self) -> str:
        if self.is_grid:
            return "grid " + ", ".join(f"{v:g}" for v in self.args)
        return f"{self.kind} " + ", ".join(f"{v:g}" for v in self.args)


@dataclass(frozen=True)
class Criterion:
    """A run succeeds when all three hold (None: that part is not checked)."""

    position_tolerance: float = 0.05  # [m], max true position error over the steady window (last 20 %)
    max_faults: Optional[int] = 0  # controller periods that faulted
    max_saturated_fraction: Optional[float] = 0.1  # of periods with a saturated wheel

    def to_dict(self) -> Dict[str, Any]:
        return {"position_tolerance": self.position_tolerance, "max_faults": self.max_faults,
                "max_saturated_fraction": self.max_saturated_fraction}

    def describe(self) -> str:
        parts = [f"max position error over the last 20 % of the run < {self.position_tolerance:g} m"]
        if self.max_faults is not None:
            parts.append("no faulted period" if self.max_faults == 0 else f"at most {self.max_faults} faulted periods")
        if self.max_saturated_fraction is not None:
            parts.append(f"a wheel saturated in at most {self.max_saturated_fraction:.0%} of the periods")
        return ", ".join(parts)


@dataclass
class Category:
    name: str
    description: str
    label: str  # the magnitude's axis label
    parameters: List[Parameter]
    samples: int  # draws per grid point
    magnitude: str  # the parameter plotted on the x axis
    overrides: Dict[str, Any]  # key -> template (numbers, Expressions, lists, maps)
    scenarios: Optional[List[str]]  # labels; None: every scenario
    criterion: Criterion
    line: int

    @property
    def grid(self) -> List[Parameter]:
        return [p for p in self.parameters if p.is_grid]

    @property
    def random(self) -> List[Parameter]:
        return [p for p in self.parameters if not p.is_grid]

    def cases_per_scenario(self) -> int:
        return math.prod(len(p.args) for p in self.grid) * self.samples  # Python integers: no overflow

    def sets_initial_pose(self) -> bool:
        return "initial_pose" in self.overrides


@dataclass
class ControllerSpec:
    label: str
    type: str
    overrides: Dict[str, Any]


@dataclass
class ScenarioSpec:
    label: str
    path: str  # absolute
    display: str  # as written


@dataclass
class SweepSpec:
    path: str
    title: str
    description: str
    seed: int
    scenarios: List[ScenarioSpec]
    controllers: List[ControllerSpec]
    categories: List[Category]
    overrides: Dict[str, Any]
    criterion: Criterion
    batch_seconds: float
    batch_runs: Optional[int]
    data: Dict[str, Any] = field(repr=False)  # the parsed file (part of the sweep's fingerprint)
    lines: Lines = field(repr=False, default_factory=dict)
    max_runs: int = MAX_RUNS  # make_plan refuses more (check_run_count)

    def scenarios_of(self, cat: Category) -> int:
        """How many of the sweep's scenarios a category applies to."""
        return sum(1 for s in self.scenarios if cat.scenarios is None or s.label in cat.scenarios)

    def category_runs(self, cat: Category) -> int:
        """The runs of one category: its cases in every scenario it applies to, times the controllers."""
        return cat.cases_per_scenario() * self.scenarios_of(cat) * len(self.controllers)

    @property
    def planned_runs(self) -> int:
        """The sweep's number of runs, counted (nothing is built)."""
        return sum(self.category_runs(c) for c in self.categories)

    def where(self, key: KeyPath) -> str:
        return _where(self.path, self.lines, key)

    def fail(self, key: KeyPath, message: str) -> NoReturn:
        _raise(self.path, self.lines, key, message)

    def scenario(self, label: str) -> ScenarioSpec:
        return next(s for s in self.scenarios if s.label == label)


def _count(n: int) -> str:
    return f"{n:,}" if n < 10 ** 15 else f"{float(n):.3g}"


def _n(n: int, what: str) -> str:
    return f"{_count(n)} {what}{'' if n == 1 else 's'}"


def _bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def check_run_count(spec: "SweepSpec", fail: Any = None, available: Optional[float] = None) -> None:
    """Refuse a sweep of more than spec.max_runs runs, counted arithmetically, or whose plan would take more
    than `available` bytes, naming its largest category (`fail(key, message)` raises; default spec.fail)."""
    total = spec.planned_runs
    cat = max(spec.categories, key=spec.category_runs)
    need = total * PLAN_BYTES_PER_RUN
    fail = fail or spec.fail
    grids = " x ".join(str(len(p.args)) for p in cat.grid) + " grid points" if cat.grid else "1 grid point"
    if total > spec.max_runs:
        fail(("categories", cat.name),
             f"the sweep has {_count(total)} runs, more than --max-runs {_count(spec.max_runs)}; this category has "
             f"{_count(spec.category_runs(cat))} ({grids} x {_n(cat.samples, 'sample')} x "
             f"{_n(spec.scenarios_of(cat), 'scenario')} x {_n(len(spec.controllers), 'controller')}). Planning them "
             f"would take about {_bytes(need)} of memory before the first run; raise --max-runs if that is meant")
    if available is not None and need > available:
        fail(("categories", cat.name), f"planning the sweep's {_count(total)} runs would take about {_bytes(need)} "
                                       f"of memory, more than the {_bytes(available)} this process has available")


class _Reader(Reader):
    """A sweep file's reader: also knows the run count a grid may not exceed."""

    def __init__(self, path: str, lines: Lines, max_runs: int = MAX_RUNS):
        super().__init__(path, lines)
        self.max_runs = max_runs


# -- templates: override values with expressions -------------------------------------------------------------

def _compile(r: _Reader, value: Any, key: KeyPath, names: Sequence[str]) -> Any:
    """Numbers and booleans stay; a string becomes an Expression over `names`; lists and maps recurse."""
    if isinstance(value, bool) or isinstance(value, (int, float)):
        return value
    if isinstance(value, str):
        try:
            expr = Expression(value)
        except ExpressionError as e:
            r.fail(key, str(e))
        unknown = sorted(n for n in expr.names if n not in names and n not in ("pi", "e"))
        if unknown:
            r.fail(key, f"{value!r}: unknown name {unknown[0]!r}; an expression reads the category's "
                        f"parameters and {', '.join(n for n in names if not n.startswith(('robot.', 'plant.')))}, "
                        f"robot.* and plant.* ({', '.join(ROBOT_FIELDS)}); a literal string is quoted inside: "
                        f"\"'paper'\"")
        return expr
    if isinstance(value, list):
        return [_compile(r, v, key + (i,), names) for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        return {k: _compile(r, v, key + (k,), names) for k, v in value.items()}
    r.fail(key, f"expected a number, an expression (a string), a list or a map, got {_show(value)}")


def evaluate(template: Any, env: Mapping[str, Any]) -> Any:
    """A compiled template's value in `env` (raises ExpressionError, its ``path`` the key inside `template`)."""
    if isinstance(template, Expression):
        return template(env)
    if isinstance(template, (list, dict)):
        items = enumerate(template) if isinstance(template, list) else template.items()
        out = {}
        for k, v in items:
            try:
                out[k] = evaluate(v, env)
            except ExpressionError as e:
                e.path = (k,) + e.path
                raise
        return list(out.values()) if isinstance(template, list) else out
    return template


def _overrides(r: _Reader, value: Any, key: KeyPath, names: Sequence[str]) -> Dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        r.fail(key, f"expected a map of scenario keys to values (e.g. plant.mass_scale: scale), got {_show(value)}")
    out = {}
    for k, v in value.items():
        if not isinstance(k, str) or not re.match(r"^[A-Za-z_][A-Za-z0-9_.]*$", k):
            r.fail(key + (k,), "expected a scenario key such as plant.mass_scale (see `backstep keys`)")
        out[k] = _compile(r, v, key + (k,), names)
    return out


# -- the parts -----------------------------------------------------------------------------------------------

def _parameter(r: _Reader, name: Any, value: Any, key: KeyPath) -> Parameter:
    if not isinstance(name, str) or not _NAME.match(name):
        r.fail(key, "a parameter name is a plain identifier (letters, digits, _)")
    if name.split(".")[0] in _RESERVED_ROOTS:
        r.fail(key, f"{name!r} is a reserved name ({', '.join(sorted(_RESERVED_ROOTS))}); choose another")
    kinds = list(_GRIDS) + list(DISTRIBUTIONS)
    if isinstance(value, list):  # shorthand for grid:
        return Parameter(name, "grid", r.numbers(value, key, "a list of numbers (a grid)"))
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Parameter(name, "grid", (r.number(value, key),))
    if not isinstance(value, Mapping) or len(value) != 1:
        r.fail(key, f"expected one of {', '.join(kinds)} (e.g. {{uniform: [0.5, 2.0]}}) or a list (a grid), "
                    f"got {_show(value)}")
    kind, args = next(iter(value.items()))
    k = key + (kind,)
    if kind not in kinds:
        close = _closest(str(kind), kinds)
        r.fail(k, f"unknown kind{'; did you mean ' + close + '?' if close else ''}; expected one of {', '.join(kinds)}")
    if kind == "grid":
        return Parameter(name, "grid", r.numbers(args, k, _GRIDS["grid"]))
    if kind == "linspace":
        a = r.numbers(args, k, _GRIDS["linspace"], 3)
        if a[2] != int(a[2]) or a[2] < 1:
            r.fail(k + (2,), f"= {a[2]!r}: expected a count >= 1 (an integer)")
        if a[2] > r.max_runs:  # np.linspace would build it: refused before, as the sweep's run count is
            r.fail(k + (2,), f"= {_count(int(a[2]))}: more grid values than the {_count(r.max_runs)} runs "
                             f"--max-runs allows")
        return Parameter(name, "grid", tuple(float(x) for x in np.linspace(a[0], a[1], int(a[2]))))
    n, what = DISTRIBUTIONS[kind]
    a = r.numbers(args, k, what, n)
    if kind in ("uniform", "integers") and not a[0] <= a[1]:
        r.fail(k, f"= {list(a)}: expected {what} with low <= high")
    if kind == "integers" and any(x != int(x) for x in a):
        r.fail(k, f"= {list(a)}: expected {what}")
    if kind == "loguniform" and not 0 < a[0] <= a[1]:
        r.fail(k, f"= {list(a)}: expected {what}")
    if kind == "normal" and not a[1] >= 0:
        r.fail(k + (1,), f"= {a[1]!r}: expected a standard deviation >= 0")
    return Parameter(name, kind, a)


def _criterion(r: _Reader, value: Any, key: KeyPath, base: Criterion) -> Criterion:
    if value is None:
        return base
    allowed = ("position_tolerance", "max_faults", "max_saturated_fraction")
    v = r.mapping(value, key, allowed)
    tol = base.position_tolerance
    if "position_tolerance" in v:
        tol = r.number(v["position_tolerance"], key + ("position_tolerance",), "a number > 0 [m]", lambda x: x > 0)
    faults = base.max_faults
    if "max_faults" in v:
        faults = None if v["max_faults"] is None else r.integer(
            v["max_faults"], key + ("max_faults",), "a count >= 0, or null (not checked)", lambda x: x >= 0)
    sat = base.max_saturated_fraction
    if "max_saturated_fraction" in v:
        sat = None if v["max_saturated_fraction"] is None else r.number(
            v["max_saturated_fraction"], key + ("max_saturated_fraction",), "a fraction in [0, 1], or null",
            lambda x: 0 <= x <= 1)
    return Criterion(tol, faults, sat)


def _scenarios(r: _Reader, value: Any, base_dir: str) -> List[ScenarioSpec]:
    key: KeyPath = ("scenarios",)
    if isinstance(value, list):
        items = []
        for i, p in enumerate(value):
            p = r.string(p, key + (i,), "a scenario file path")
            items.append((os.path.splitext(os.path.basename(p))[0], p, key + (i,)))
    elif isinstance(value, Mapping) and value:
        items = [(k, r.string(p, key + (k,), "a scenario file path (relative to the sweep file)"), key + (k,))
                 for k, p in value.items()]
    else:
        r.fail(key, f"expected a map label: scenario file (relative to the sweep file), got {_show(value)}")
    out: List[ScenarioSpec] = []
    for label, p, k in items:
        if not isinstance(label, str) or not _LABEL.match(label):
            r.fail(k, "a scenario label is letters, digits and _ . + -")
        if any(s.label == label for s in out):
            r.fail(k, f"scenario label {label!r} used twice")
        full = os.path.normpath(os.path.join(base_dir, os.path.expanduser(p)))
        if not os.path.isfile(full):
            r.fail(k, f"{p}: no such scenario file (looked for {full})")
        out.append(ScenarioSpec(label, full, p))
    return out


def _controllers(r: _Reader, value: Any, names: Sequence[str]) -> List[ControllerSpec]:
    key: KeyPath = ("controllers",)
    types = list(_core.controller_types())
    if value in (None, "all"):
        return [ControllerSpec(t, t, {}) for t in types]
    out: List[ControllerSpec] = []
    if isinstance(value, list) and value:
        for i, t in enumerate(value):
            if t not in types:
                r.fail(key + (i,), f"{t!r} is not a controller; expected some of {', '.join(types)}")
            if any(c.label == t for c in out):
                r.fail(key + (i,), f"{t!r} listed twice")
            out.append(ControllerSpec(t, t, {}))
        return out
    if isinstance(value, Mapping) and value:
        for label, c in value.items():
            k = key + (label,)
            if not isinstance(label, str) or not _LABEL.match(label):
                r.fail(k, "a controller label is letters, digits and _ . + -")
            c = r.mapping(c if c is not None else {"type": label}, k, ("type", "overrides"))
            t = c.get("type", label)
            if t not in types:
                r.fail(k + ("type",), f"{t!r} is not a controller; expected one of {', '.join(types)}")
            out.append(ControllerSpec(label, t, _overrides(r, c.get("overrides"), k + ("overrides",), names)))
        return out
    r.fail(key, f"expected 'all', a list of {', '.join(types)}, or a map label: {{type, overrides}}")


def _category(r: _Reader, name: Any, value: Any, scenario_labels: Sequence[str], base: Criterion) -> Category:
    key: KeyPath = ("categories", name)
    if not isinstance(name, str) or not _LABEL.match(name):
        r.fail(key, "a category name is letters, digits and _ . + -")
    allowed = ("description", "label", "parameters", "samples", "magnitude", "overrides", "scenarios", "success")
    v = r.mapping(value, key, allowed, required=("parameters", "overrides"))
    pv = v["parameters"]
    if not isinstance(pv, Mapping) or not pv:
        r.fail(key + ("parameters",), f"expected a map name: grid or distribution, got {_show(pv)}")
    params = [_parameter(r, n, p, key + ("parameters", n)) for n, p in pv.items()]
    samples = r.integer(v.get("samples", 1), key + ("samples",), "draws per grid point >= 1", lambda x: x >= 1)
    magnitude = v.get("magnitude", params[0].name)
    if magnitude not in [p.name for p in params]:
        r.fail(key + ("magnitude",), f"{magnitude!r} is not a parameter of this category; expected one of "
                                     f"{', '.join(p.name for p in params)}")
    names = list(base_names()) + [p.name for p in params]
    overrides = _overrides(r, v["overrides"], key + ("overrides",), names)
    if not overrides:
        r.fail(key + ("overrides",), "expected at least one scenario key")
    scen = v.get("scenarios")
    if scen is not None:
        if not isinstance(scen, list) or not scen:
            r.fail(key + ("scenarios",), f"expected a list of scenario labels, got {_show(scen)}")
        for i, s in enumerate(scen):
            if s not in scenario_labels:
                r.fail(key + ("scenarios", i), f"{s!r} is not a scenario of this sweep; expected some of "
                                              f"{', '.join(scenario_labels)}")
    desc = v.get("description", "")
    label = v.get("label", magnitude)
    r.string(desc, key + ("description",))
    r.string(label, key + ("label",))
    crit = _criterion(r, v.get("success"), key + ("success",), base)
    return Category(name, desc, label, params, samples, magnitude, overrides, scen, crit,
                    r.lines.get(key, 0))


def load_sweep(path: "str | os.PathLike[str]", max_runs: int = MAX_RUNS) -> SweepSpec:
    """Read and check a sweep file. Raises backstep.ConfigError (``FILE:LINE: KEY: message``), also for a
    sweep of more than `max_runs` runs (counted, not built)."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read(MAX_FILE_CHARS + 1)  # /dev/zero, or a file that is not a sweep file, is not read whole
    except OSError as e:
        _raise(path, {}, (), f"cannot read the sweep file: {e.strerror}")
    except UnicodeDecodeError:
        _raise(path, {}, (), "not a text file (UTF-8)")
    if len(text) > MAX_FILE_CHARS:
        _raise(path, {}, (), f"more than {MAX_FILE_CHARS:,} characters: not a sweep file (a sweep file is a few "
                             f"kilobytes)")
    try:
        data, lines = load_with_lines(text)
    except YamlError as e:
        _raise(path, {e.key: e.line} if e.line else {}, e.key, str(e))
    r = _Reader(path, lines, max_runs)
    top = ("title", "description", "seed", "scenarios", "controllers", "overrides", "success", "batch", "categories")
    if data is None:
        r.fail((), "empty sweep file; expected a map with seed, scenarios, controllers, categories")
    data = r.mapping(data, (), top, required=("seed", "scenarios", "categories"))
    seed = r.integer(data["seed"], ("seed",), "a seed in [0, 2^63)", lambda x: 0 <= x < 2 ** 63)
    scenarios = _scenarios(r, data["scenarios"], os.path.dirname(os.path.abspath(path)))
    names = list(base_names())
    controllers = _controllers(r, data.get("controllers", "all"), names)
    overrides = _overrides(r, data.get("overrides"), ("overrides",), names)
    criterion = _criterion(r, data.get("success"), ("success",), Criterion())
    batch = r.mapping(data.get("batch") or {}, ("batch",), ("seconds", "runs"))
    batch_seconds = r.number(batch.get("seconds", 0.5), ("batch", "seconds"), "a task length in [0.1, 60] s",
                             lambda x: 0.1 <= x <= 60)
    batch_runs = batch.get("runs")
    if batch_runs is not None:
        batch_runs = r.integer(batch_runs, ("batch", "runs"), "runs per task >= 1", lambda x: x >= 1)
    cats = data["categories"]
    if not isinstance(cats, Mapping) or not cats:
        r.fail(("categories",), f"expected a map name: {{parameters, overrides, ...}}, got {_show(cats)}")
    labels = [s.label for s in scenarios]
    categories = [_category(r, n, c, labels, criterion) for n, c in cats.items()]
    title = data.get("title", "Robustness sweep")
    description = data.get("description", "")
    r.string(title, ("title",))
    r.string(description, ("description",))
    spec = SweepSpec(os.path.abspath(path), title, description, seed, scenarios, controllers, categories,
                     overrides, criterion, batch_seconds, batch_runs, data, lines, max_runs)
    check_run_count(spec, r.fail)  # named as the file was given, as the errors above
    return spec
