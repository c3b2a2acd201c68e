"""A sweep's runs, their inputs and seeds, and the batches they are computed in.

Cases are enumerated in the file's order: scenario, category, grid point
(the product of the category's grids), draw. Case k's random parameters are
drawn from ``SeedSequence(sweep seed, spawn_key=(k,))``, so a case is the same
whatever the worker count, the batching or the order in which batches finish.
Every controller runs every case (common random numbers: the controllers are
compared on the same perturbations), and run ``k * n_controllers + j`` is case
k with controller j.

Batches group runs of one scenario, category and controller (one call of the
batched simulator each) and are sized from a cost model to take about
``batch.seconds``; they depend only on the sweep file, so a batch's results
file is the same in every execution of the sweep.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from typing import Any, Dict, Iterator, List, Optional, Sequence

import numpy as np

from .. import _core
from ..simulate import load_scenario, simulate
from . import kernel
from .expressions import ExpressionError
from .spec import ROBOT_FIELDS, Category, SweepSpec, check_run_count, evaluate

__all__ = ["Plan", "Batch", "BaseScenario", "make_plan", "PLAN_FORMAT"]

PLAN_FORMAT = 1  # bump when the meaning of a plan's rows changes (part of the fingerprint)


@dataclass
class BaseScenario:
    label: str
    path: str
    env: Dict[str, Any]  # the names expressions read (ref.x, robot.half_track, ...)
    start: List[float]
    ref: List[float]
    periods: int
    settings: Dict[str, Any]


@dataclass
class Batch:
    index: int
    scenario: str
    scenario_path: str
    category: str
    controller: str
    controller_type: str
    runs: np.ndarray  # int64 run indices, increasing
    estimated_seconds: float


@dataclass
class Plan:
    spec: SweepSpec
    bases: Dict[str, BaseScenario]
    columns: Dict[str, Any]  # per-run inputs: name -> numpy array or list (see input_columns())
    overrides: List[Dict[str, Any]]  # per run, the scenario overrides it runs with
    params: List[str]  # every parameter name (a column "p.<name>" each)
    batches: List[Batch]
    metric_keys: List[str]
    fingerprint: str

    @property
    def runs(self) -> int:
        return len(self.overrides)

    def task(self, batch: Batch) -> "kernel.Task":
        return kernel.Task(batch.index, batch.scenario_path, batch.controller_type,
                           [self.overrides[i] for i in batch.runs])


def _base(spec: SweepSpec, label: str) -> BaseScenario:
    s = spec.scenario(label)
    global_env = {}
    try:
        cfg = load_scenario(s.path)
        env = _environment(cfg)
        global_env = evaluate(spec.overrides, env)
        cfg = load_scenario(s.path, global_env)
    except (_core.ConfigError, ExpressionError, ValueError) as e:
        key = ("overrides",) + (e.path if isinstance(e, ExpressionError) else ()) if spec.overrides else \
            ("scenarios", label)
        spec.fail(key, f"{s.display}: {e}")
    from ..compare import scenario_settings

    env = _environment(cfg)
    return BaseScenario(label, s.path, env, [float(x) for x in cfg.initial_pose],
                        [env["ref.x"], env["ref.y"], env["ref.theta"]], int(cfg.periods()),
                        {**scenario_settings(cfg), "file_sha256": _sha256_file(s.path)})


def _environment(cfg: Any) -> Dict[str, Any]:
    ref = _core.make_trajectory(cfg.trajectory).sample(0.0)
    env: Dict[str, Any] = {
        "ref.x": float(ref.pose[0]), "ref.y": float(ref.pose[1]), "ref.theta": float(ref.pose[2]),
        "ref.v": float(ref.v), "ref.omega": float(ref.omega),
        "start.x": float(cfg.initial_pose[0]), "start.y": float(cfg.initial_pose[1]),
        "start.theta": float(cfg.initial_pose[2]),
        "duration": float(cfg.duration), "control_period": float(cfg.control_period),
    }
    for f in ROBOT_FIELDS:
        env[f"robot.{f}"] = float(getattr(cfg.robot, f))
        env[f"plant.{f}"] = float(getattr(cfg.plant.robot, f))
    return env


def _sha256_file(path: str) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def case_seed(sweep_seed: int, case: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(sweep_seed, spawn_key=(case,))


def _cases(spec: SweepSpec, cat: Category) -> Iterator[Dict[str, Any]]:
    """The grid points of a category, each repeated `samples` times (random parameters drawn later), one at a
    time (their number is counted and bounded before: spec.check_run_count)."""
    grid = cat.grid
    for level, values in enumerate(itertools.product(*[p.args for p in grid])):
        for draw in range(cat.samples):
            yield {"level": level, "draw": draw, "grid": dict(zip([p.name for p in grid], values))}


def make_plan(spec: SweepSpec, validate: bool = True) -> Plan:
    """Every run of the sweep, its batches and its fingerprint. Raises ConfigError for a bad category, and for
    a sweep of more than spec.max_runs runs (counted before anything is built)."""
    check_run_count(spec)
    bases = {s.label: _base(spec, s.label) for s in spec.scenarios}
    params = sorted({p.name for c in spec.categories for p in c.parameters})
    n_ctrl = len(spec.controllers)
    ctrl_overrides = []
    for ci, c in enumerate(spec.controllers):
        per_base = {}
        for label, b in bases.items():
            try:
                per_base[label] = evaluate(c.overrides, b.env)
            except ExpressionError as e:
                spec.fail(("controllers", c.label, "overrides") + e.path, str(e))
        ctrl_overrides.append(per_base)

    cols: Dict[str, list] = {k: [] for k in ("case", "scenario", "category", "level", "draw", "magnitude", "seed",
                                             "controller", "controller_type")}
    pcols: Dict[str, list] = {p: [] for p in params}
    starts: List[List[float]] = []
    refs: List[List[float]] = []
    overrides: List[Dict[str, Any]] = []
    case_values: List[Dict[str, float]] = []
    groups: Dict[tuple, List[int]] = {}
    checks: Dict[tuple, Dict[str, Any]] = {}  # (scenario, category) -> {"runs": [...], ...} for validation
    case = 0
    for s in spec.scenarios:
        base = bases[s.label]
        global_ov = evaluate(spec.overrides, base.env)
        for cat in spec.categories:
            if cat.scenarios is not None and s.label not in cat.scenarios:
                continue
            for c in _cases(spec, cat):
                ss = case_seed(spec.seed, case)
                rng = np.random.default_rng(ss)
                values = dict(c["grid"])
                for p in cat.random:
                    values[p.name] = p.draw(rng)
                seed = int(ss.generate_state(1, np.uint32)[0] & 0x7FFFFFFF)
                env = {**base.env, **values, "seed": seed, "case": case}
                try:
                    cat_ov = evaluate(cat.overrides, env)
                except ExpressionError as e:
                    spec.fail(("categories", cat.name, "overrides") + e.path, f"with {_show_values(values)}: {e}")
                case_values.append(values)
                pose = cat_ov.get("initial_pose", global_ov.get("initial_pose", base.start))
                start = _pose(pose) or base.start
                for ci, ctrl in enumerate(spec.controllers):
                    run = len(overrides)
                    assert run == case * n_ctrl + ci
                    ov = {**global_ov, **ctrl_overrides[ci][s.label], **cat_ov}
                    overrides.append(ov)
                    cols["case"].append(case)
                    cols["scenario"].append(s.label)
                    cols["category"].append(cat.name)
                    cols["level"].append(c["level"])
                    cols["draw"].append(c["draw"])
                    cols["magnitude"].append(float(values[cat.magnitude]))
                    cols["seed"].append(seed)
                    cols["controller"].append(ctrl.label)
                    cols["controller_type"].append(ctrl.type)
                    for p in params:
                        pcols[p].append(float(values[p]) if p in values else math.nan)
                    starts.append(start)
                    refs.append(base.ref)
                    groups.setdefault((s.label, cat.name, ci), []).append(run)
                ch = checks.setdefault((s.label, cat.name), {"first": case * n_ctrl, "extremes": {}})
                for name, v in values.items():
                    lo, hi = ch["extremes"].get(name, ((math.inf, -1), (-math.inf, -1)))
                    ch["extremes"][name] = (min(lo, (v, case * n_ctrl)), max(hi, (v, case * n_ctrl)))
                case += 1
    if not overrides:
        spec.fail(("categories",), "no runs: no category applies to any scenario")

    if validate:
        _validate(spec, bases, overrides, cols, case_values, checks, ctrl_overrides)

    batches: List[Batch] = []
    for (label, cat_name, ci), runs in groups.items():
        ctrl = spec.controllers[ci]
        est = kernel.estimated_seconds(ctrl.type, bases[label].periods,
                                       _runs_in_simd_kernel(bases[label].path, ctrl.type, overrides[runs[0]]))
        size = spec.batch_runs or max(1, int(round(spec.batch_seconds / est)))
        for chunk in np.array_split(np.asarray(runs, dtype=np.int64), math.ceil(len(runs) / size)):
            batches.append(Batch(len(batches), label, bases[label].path, cat_name, ctrl.label, ctrl.type, chunk,
                                 est * len(chunk)))

    columns: Dict[str, Any] = {
        "run": np.arange(len(overrides), dtype=np.int64),
        "case": np.asarray(cols["case"], dtype=np.int64),
        "scenario": cols["scenario"], "category": cols["category"],
        "level": np.asarray(cols["level"], dtype=np.int32), "draw": np.asarray(cols["draw"], dtype=np.int32),
        "magnitude": np.asarray(cols["magnitude"], dtype=np.float64),
        "seed": np.asarray(cols["seed"], dtype=np.int64),
        "controller": cols["controller"], "controller_type": cols["controller_type"],
    }
    for p in params:
        columns[f"p.{p}"] = np.asarray(pcols[p], dtype=np.float64)
    st, rf = np.asarray(starts, dtype=np.float64), np.asarray(refs, dtype=np.float64)
    for i, axis in enumerate(("x", "y", "theta")):
        columns[f"start_{axis}"] = st[:, i]
        columns[f"ref_{axis}"] = rf[:, i]
    columns["overrides"] = [json.dumps(ov, sort_keys=True, separators=(",", ":")) for ov in overrides]
    first = spec.scenarios[0].path
    probe = simulate(first, "fixed", {"duration": bases[spec.scenarios[0].label].env["control_period"]})
    metric_keys = list(probe.metrics)
    plan = Plan(spec, bases, columns, overrides, params, batches, metric_keys, "")
    plan.fingerprint = _fingerprint(plan)
    return plan


def _pose(value: Any) -> Optional[List[float]]:
    try:
        pose = [float(v) for v in value]
    except (TypeError, ValueError):
        return None
    return pose if len(pose) == 3 else None


def _show_values(values: Dict[str, float]) -> str:
    return ", ".join(f"{k} = {v:.6g}" for k, v in values.items())


def _runs_in_simd_kernel(path: str, controller: str, overrides: Dict[str, Any]) -> bool:
    """Whether simulate_batch runs this group's runs in its SIMD kernel (judged by the first; a group's runs
    differ only in values): the computed-torque controllers and the real loop's imperfections go to the
    scalar core and cost what simulate() costs, so their tasks are sized by the loop's cost."""
    if not kernel.batched_simulator():
        return False
    reason = getattr(_core, "batch_scalar_reason", None)
    if reason is None:
        return True
    try:
        return reason(load_scenario(path, overrides), controller) is None
    except (_core.ConfigError, ValueError):
        return False  # a run the core rejects: validation names it, or its row holds the error


def _validate(spec: SweepSpec, bases: Dict[str, BaseScenario], overrides: Sequence[Dict[str, Any]],
              cols: Dict[str, list], case_values: Sequence[Dict[str, float]], checks: Dict[tuple, Dict[str, Any]],
              ctrl_overrides: List[Dict]) -> None:
    """Load the runs a typo or an out-of-range value would show in: each controller's overrides once per
    scenario, and per scenario and category its first case and the cases at each parameter's extremes."""
    for ci, c in enumerate(spec.controllers):
        for label, b in bases.items():
            try:
                load_scenario(b.path, {**evaluate(spec.overrides, b.env), **ctrl_overrides[ci][label]})
            except (_core.ConfigError, ValueError) as e:
                spec.fail(("controllers", c.label, "overrides") if c.overrides else ("overrides",),
                          f"in scenario {label}: {e}")
    for (label, cat_name), ch in checks.items():
        runs = {ch["first"]}
        for (lo, run_lo), (hi, run_hi) in ch["extremes"].values():
            runs.update((run_lo, run_hi))
        for run in sorted(runs):
            try:
                load_scenario(bases[label].path, overrides[run])
            except (_core.ConfigError, ValueError) as e:
                case = cols["case"][run]
                spec.fail(("categories", cat_name, "overrides"),
                          f"in scenario {label}, case {case} ({_show_values(case_values[case])}): {e}")


def _fingerprint(plan: Plan) -> str:
    h = hashlib.sha256()
    doc = {"format": PLAN_FORMAT, "spec": plan.spec.data, "criterion": plan.spec.criterion.to_dict(),
           "categories": {c.name: c.criterion.to_dict() for c in plan.spec.categories},
           "bases": {k: b.settings for k, b in plan.bases.items()}, "metrics": plan.metric_keys,
           "batches": [[b.scenario, b.controller_type, int(b.runs[0]), int(b.runs[-1])] for b in plan.batches]}
    h.update(json.dumps(doc, sort_keys=True, default=str).encode())
    for ov in plan.columns["overrides"]:
        h.update(ov.encode())
        h.update(b"\n")
    return h.hexdigest()
