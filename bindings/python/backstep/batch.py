"""simulate_batch(): many runs in one call, SIMD across runs in C++.

The runs of the fixed, adaptive-exact and adaptive-nn controllers advance
together in a SIMD kernel (one run per lane; SSE2, AVX2 or AVX-512, chosen at
run time); every other run, and any run the kernel hands back (a fault, a
non-finite value), is run by the scalar core. Either way each run's log and
metrics are exactly those ``simulate()`` gives. The loop runs with the GIL
released. adaptive-nn's pre-training is done once per distinct robot.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import _core
from ._yaml import Overrides
from .simulate import Log, ScenarioLike, scenario_config

__all__ = ["simulate_batch", "BatchResult"]


class BatchResult:
    """What simulate_batch() returns; ``len()`` is the number of runs.

    - ``metrics``: metric name -> 1-D array, one element per run: the keys of
      ``simulate(...).metrics`` (``reach_time_s`` is NaN where the error never
      settled; ``samples`` integers) plus ``"faults"``
    - ``logs``: one :class:`Log` per run (with ``logs=True``; otherwise empty)
    - ``batched``: per run, True where the SIMD kernel ran it
    - ``controllers``, ``scenarios``: per run, the controller's and the scenario's name
    - ``kernel``: the kernel's instruction set ("sse2", "avx2", "avx512")
    """

    __slots__ = ("_runs", "metrics", "logs", "batched", "controllers", "scenarios", "kernel")

    def __init__(self, runs: _core.BatchRuns, logs: bool):
        self._runs = runs  # owns the log buffers the views share
        self.metrics: Dict[str, np.ndarray] = dict(runs.metric_columns())
        self.logs: List[Log] = [Log(runs.log(i)) for i in range(len(runs))] if logs else []
        self.batched: np.ndarray = runs.batched
        self.controllers: List[str] = list(runs.controllers)
        self.scenarios: List[str] = list(runs.scenarios)
        self.kernel: str = runs.kernel

    def __len__(self) -> int:
        return len(self._runs)

    def __repr__(self) -> str:
        return (f"<BatchResult: {len(self)} runs, {int(np.count_nonzero(self.batched))} by the {self.kernel} kernel, "
                f"{len(self) - int(np.count_nonzero(self.batched))} by the scalar core>")


def _is_one_scenario(value) -> bool:
    return isinstance(value, (str, os.PathLike, Mapping, _core.ScenarioConfig))


def simulate_batch(scenarios, controller: Optional[str] = None, *, overrides: Optional[Sequence[Overrides]] = None,
                   logs: bool = False) -> BatchResult:
    """Run many scenarios in one call of the C++ core.

    - ``scenarios``: a list of scenarios (each a YAML path, a dict or a ScenarioConfig, as simulate()
      takes), or, with ``overrides``, one base scenario;
    - ``controller``: one of ``backstep.controller_types()`` for every run; None runs each scenario's own;
    - ``overrides``: with one base scenario, a list of override sets (each like simulate()'s
      overrides), one run each;
    - ``logs``: keep every run's log (``result.logs``); metrics only otherwise.

    Raises backstep.ConfigError for a bad file, key or value, ValueError for an unknown controller,
    a controller driven from Python (``external_command_types()``: nmpc, whose planner runs in
    Python every period; use simulate()) or a parameter the core rejects, before any run starts.
    """
    if overrides is not None:
        if not _is_one_scenario(scenarios):
            raise TypeError("simulate_batch: with overrides, scenarios is one base scenario (a path, a dict or a "
                            f"ScenarioConfig), not {type(scenarios).__name__}")
        if isinstance(overrides, (str, Mapping)):
            raise TypeError("simulate_batch: overrides is a list of override sets, one per run "
                            "(e.g. [{'controller.gains.k_y': 5}, {'controller.gains.k_y': 10}])")
        configs = [scenario_config(scenarios, o) for o in overrides]
    else:
        if _is_one_scenario(scenarios):
            raise TypeError("simulate_batch: scenarios is a list of scenarios (or one base scenario with "
                            "overrides=[...]); for one run use backstep.simulate")
        configs = [scenario_config(s) for s in scenarios]
    external = set(_core.external_command_types())
    for i, cfg in enumerate(configs):
        name = controller or cfg.controller.type
        if name in external:
            raise ValueError(f"simulate_batch: run {i}: controller '{name}' is driven from Python every period "
                             f"(its planner is not in the C++ core); run it with backstep.simulate")
    runs = _core.run_batch(configs, controller or "", bool(logs))
    return BatchResult(runs, bool(logs))
