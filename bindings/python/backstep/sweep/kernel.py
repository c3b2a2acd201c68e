"""The work of one task: a batch of runs of one base scenario and one controller.

On a worker, :func:`run_batch` calls ``backstep.simulate_batch`` (the batched
simulator) when the package has it, and otherwise ``backstep.simulate`` in a
loop, with the same result: one array per metric (NaN where a metric is null,
e.g. a reach time that never came) plus ``faults``, and per run the error of a
run whose configuration the core rejected (its metrics NaN). A run's error
never fails the batch, so no other run's result is lost with it.
"""

from __future__ import annotations

import os
import socket
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

__all__ = ["Task", "TaskResult", "run_batch", "simulate_runs", "simulate_loop", "estimated_seconds",
           "batched_simulator", "worker_probe"]

INTEGER_METRICS = ("samples", "faults")


@dataclass
class Task:
    batch: int
    scenario: str  # the base scenario file (absolute path, as the workers see it)
    controller: str  # controller type
    overrides: List[Dict[str, Any]]  # one run each


@dataclass
class TaskResult:
    batch: int
    metrics: Dict[str, np.ndarray]  # metric key -> one value per run; "faults" too
    errors: List[Optional[str]]  # per run: None, or why the run could not be made
    seconds: float  # compute time on the worker (wall)
    cpu_seconds: float  # the computing thread's CPU time (unaffected by other processes on the machine)
    batched: bool  # simulate_batch did the work
    worker: str  # host:pid


def batched_simulator() -> bool:
    import backstep

    return hasattr(backstep, "simulate_batch")


def _as_column(key: str, values: Sequence[Any]) -> np.ndarray:
    if key in INTEGER_METRICS:
        return np.asarray([-1 if v is None else int(v) for v in values], dtype=np.int64)
    return np.asarray([np.nan if v is None else float(v) for v in values], dtype=np.float64)


def simulate_loop(scenario: str, controller: str, overrides: Sequence[Dict[str, Any]]) -> Tuple[Dict[str, np.ndarray],
                                                                                          List[Optional[str]]]:
    """simulate() run by run: the reference the batched simulator must equal (and the path without it)."""
    import backstep

    rows: List[Optional[Dict[str, Any]]] = []
    errors: List[Optional[str]] = []
    for ov in overrides:
        try:
            r = backstep.simulate(scenario, controller, ov)
        except (backstep.ConfigError, ValueError, RuntimeError) as e:
            rows.append(None)
            errors.append(str(e) or type(e).__name__)
            continue
        rows.append({**r.metrics, "faults": r.faults})
        errors.append(None)
    keys = next((list(r) for r in rows if r is not None), ["faults"])
    metrics = {k: _as_column(k, [None if r is None else r[k] for r in rows]) for k in keys}
    return metrics, errors


def simulate_runs(scenario: str, controller: str, overrides: Sequence[Dict[str, Any]]) -> Tuple[
        Dict[str, np.ndarray], List[Optional[str]], bool]:
    """Metrics of each run of `scenario` with `controller` and one override dict per run.

    Returns (metrics, errors, batched). The batched simulator rejects a whole
    call for one bad run; then the loop finds which run it was.
    """
    import backstep

    if batched_simulator():
        try:
            res = backstep.simulate_batch(scenario, controller, overrides=list(overrides))
        except (backstep.ConfigError, ValueError, RuntimeError):
            pass
        else:
            metrics = {k: _as_column(k, np.asarray(v).tolist()) for k, v in res.metrics.items()}
            return metrics, [None] * len(overrides), True
    metrics, errors = simulate_loop(scenario, controller, overrides)
    return metrics, errors, False


def run_batch(task: Task) -> TaskResult:
    """A Dask task: run one batch (on a worker)."""
    t0, c0 = time.perf_counter(), time.thread_time()
    metrics, errors, batched = simulate_runs(task.scenario, task.controller, task.overrides)
    return TaskResult(task.batch, metrics, errors, time.perf_counter() - t0, time.thread_time() - c0, batched,
                      f"{socket.gethostname()}:{os.getpid()}")


def worker_probe(paths: Sequence[str]) -> Dict[str, Any]:
    """Run on each worker before a sweep: its backstep version and which scenario files it cannot see."""
    import backstep

    return {"version": getattr(backstep, "__version__", "?"), "missing": [p for p in paths if not os.path.isfile(p)],
            "batched": batched_simulator()}


# Seconds a run costs, for sizing batches (not for any result): measured on
# the 2-core development machine (circular scenario, 4000 periods), per
# control period and per run. adaptive-nn's pre-training (an identification
# run at construction) dominates its runs in the loop; the batched simulator
# does it once per distinct robot.
_LOOP_PER_PERIOD = {"fixed": 1.05e-6, "adaptive-exact": 1.2e-6, "adaptive-nn": 1.8e-6, "computed-torque": 1.1e-6,
                    "nn-computed-torque": 1.2e-6}
_LOOP_SETUP = {"adaptive-nn": 0.08}
_BATCHED_PER_PERIOD = {"fixed": 1.0e-7, "adaptive-exact": 1.5e-7, "adaptive-nn": 3.0e-7, "computed-torque": 1.0e-7,
                       "nn-computed-torque": 3.0e-7}
_BATCHED_SETUP = {"adaptive-nn": 0.01}


def estimated_seconds(controller: str, periods: int, batched: Optional[bool] = None) -> float:
    """The cost model: seconds one run of `periods` control periods takes."""
    if batched is None:
        batched = batched_simulator()
    if batched:
        return 2e-5 + _BATCHED_SETUP.get(controller, 0.0) + periods * _BATCHED_PER_PERIOD.get(controller, 3e-7)
    return 8e-4 + _LOOP_SETUP.get(controller, 0.0) + periods * _LOOP_PER_PERIOD.get(controller, 1.8e-6)
