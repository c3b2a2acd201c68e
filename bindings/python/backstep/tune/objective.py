"""A trial's score: its parameters on a fixed set of perturbed runs, judged as the sweep judges them.

The run set is the sweep's own plan (:func:`backstep.sweep.plan.make_plan`) of the tuning file's sweep
with the tuned scenarios in place of the sweep's, the tuned controller alone and, optionally, a subset of
its categories and fewer draws: the same cases, seeds and overrides a sweep of that file would run, and
the same for every trial (common random numbers: trials are compared on the same perturbations). A run's
success is :func:`backstep.sweep.outcome.judge` with its category's criterion; the runs are made by
:func:`backstep.sweep.kernel.simulate_runs` (``simulate_batch``, one call per scenario).

A trial *fails* (never a NaN) when a run cannot be made (the core rejects its parameters, or the kernel
raises), or diverges (a non-finite IAE or effort); the reason names the run.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

from ..sweep import kernel
from ..sweep.outcome import judge
from ..sweep.spec import ControllerSpec, Criterion, ScenarioSpec, SweepSpec, load_sweep

__all__ = ["RunSet", "Score", "make_run_set", "score", "IAE", "EFFORT"]

IAE = "position_iae_m_s"
EFFORT = "control_effort_n2m2_s"


@dataclass
class Group:
    scenario: str  # the base scenario file
    label: str
    overrides: List[Dict[str, Any]]  # one per run, without the trial's parameters
    categories: List[str]  # per run


@dataclass
class RunSet:
    controller: str
    groups: List[Group]
    criteria: Dict[str, Criterion]  # category -> its criterion
    categories: List[str]  # in the sweep file's order
    fingerprint: str

    @property
    def runs(self) -> int:
        return sum(len(g.overrides) for g in self.groups)


@dataclass
class Score:
    ok: bool
    reason: str = ""  # why the trial failed
    iae: float = math.nan  # mean position IAE over the runs [m s]
    effort: float = math.nan  # mean control effort [N^2 m^2 s]
    success: float = math.nan  # robustness score: the mean of the category success rates
    saturation: float = math.nan  # mean saturated fraction of the periods
    per_category: Optional[Dict[str, float]] = None  # category -> success rate
    runs: int = 0
    seconds: float = 0.0

    def to_dict(self) -> Dict[str, Any]:
        return dataclasses.asdict(self)


def _scenario_spec(path: str) -> ScenarioSpec:
    import os

    return ScenarioSpec(os.path.splitext(os.path.basename(path))[0], os.path.abspath(path), path)


def make_run_set(space: Any, scenarios: Sequence[str], overrides: Optional[Mapping[str, Any]] = None) -> RunSet:
    """The runs every trial of `space` is scored on (see the module's doc). `overrides`: scenario keys for
    every run (the robot tuned for, e.g. {"plant.mass_scale": 2}), before the categories'."""
    from ..sweep.plan import make_plan

    sweep = load_sweep(space.runs.sweep)
    cats = sweep.categories
    if space.runs.categories is not None:
        names = [c.name for c in cats]
        for i, n in enumerate(space.runs.categories):
            if n not in names:
                space.fail(("runs", "categories", i), f"{n!r} is not a category of {space.runs.sweep}; expected "
                                                      f"some of {', '.join(names)}")
        cats = [c for c in cats if c.name in space.runs.categories]
    tuned = {p.key for p in space.params}
    for c in cats:
        clash = sorted(tuned & set(c.overrides))
        if clash:
            space.fail(("runs", "categories"), f"category {c.name} of the sweep sets {clash[0]}, a tuned parameter")
    cats = [dataclasses.replace(c, scenarios=None, samples=space.runs.samples or c.samples) for c in cats]
    labels: List[str] = []
    specs = []
    for path in scenarios:
        s = _scenario_spec(path)
        label, n = s.label, 2
        while label in labels:
            label, n = f"{s.label}.{n}", n + 1
        labels.append(label)
        specs.append(dataclasses.replace(s, label=label))
    glob = {**sweep.overrides, **{k: v for k, v in (overrides or {}).items()}}
    spec: SweepSpec = dataclasses.replace(sweep, scenarios=specs, categories=cats, overrides=glob,
                                          controllers=[ControllerSpec(space.controller, space.controller, {})],
                                          seed=sweep.seed if space.runs.seed is None else space.runs.seed)
    plan = make_plan(spec, validate=True)
    groups: Dict[str, Group] = {}
    for i, ov in enumerate(plan.overrides):
        label = plan.columns["scenario"][i]
        g = groups.setdefault(label, Group(spec.scenario(label).path, label, [], []))
        g.overrides.append(ov)
        g.categories.append(plan.columns["category"][i])
    fp = hashlib.sha256(json.dumps({"plan": plan.fingerprint, "controller": space.controller},
                                   sort_keys=True).encode()).hexdigest()
    return RunSet(space.controller, list(groups.values()), {c.name: c.criterion for c in cats},
                  [c.name for c in cats], fp)


def score(runs: RunSet, params: Mapping[str, Any]) -> Score:
    """Run every run of `runs` with the trial's parameters (scenario overrides, applied last) and score it."""
    t0 = time.perf_counter()
    iae: List[np.ndarray] = []
    effort: List[np.ndarray] = []
    sat: List[np.ndarray] = []
    success: Dict[str, List[np.ndarray]] = {c: [] for c in runs.categories}
    extra = dict(params)
    for g in runs.groups:
        ovs = [{**ov, **extra} for ov in g.overrides]
        try:
            metrics, errors, _ = kernel.simulate_runs(g.scenario, runs.controller, ovs)
        except Exception as e:  # the kernel itself failed: the trial fails, with why
            return Score(False, f"{g.label}: {type(e).__name__}: {e}", runs=runs.runs,
                         seconds=time.perf_counter() - t0)
        bad = next((i for i, e in enumerate(errors) if e is not None), None)
        if bad is not None:
            return Score(False, f"{g.label}, run {bad} ({g.categories[bad]}): the core rejects it: {errors[bad]}",
                         runs=runs.runs, seconds=time.perf_counter() - t0)
        a = np.asarray(metrics[IAE], dtype=np.float64)
        b = np.asarray(metrics[EFFORT], dtype=np.float64)
        for name, col in ((IAE, a), (EFFORT, b)):
            nonfinite = np.flatnonzero(~np.isfinite(col))
            if nonfinite.size:
                i = int(nonfinite[0])
                return Score(False, f"{g.label}, run {i} ({g.categories[i]}): diverged ({name} = {col[i]})",
                             runs=runs.runs, seconds=time.perf_counter() - t0)
        iae.append(a)
        effort.append(b)
        sat.append(np.asarray(metrics["saturated_fraction"], dtype=np.float64))
        cats = np.asarray(g.categories)
        for c in runs.categories:
            m = cats == c
            if m.any():
                sub = {k: np.asarray(v)[m] for k, v in metrics.items()}
                success[c].append(judge(runs.criteria[c], sub, [None] * int(m.sum()))["success"])
    per_cat = {c: float(np.mean(np.concatenate(v))) for c, v in success.items() if v}
    return Score(True, "", float(np.mean(np.concatenate(iae))), float(np.mean(np.concatenate(effort))),
                 float(np.mean(list(per_cat.values()))), float(np.mean(np.concatenate(sat))), per_cat, runs.runs,
                 time.perf_counter() - t0)
