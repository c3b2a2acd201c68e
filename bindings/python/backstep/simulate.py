"""simulate(): one scenario, one controller, run by the C++ core.

The loop runs in C++ with the GIL released. The result's log is a read-only
mapping from the column names of the core's ``LogRow`` to 1-D numpy arrays
that are strided views into the one buffer the run owns: nothing is copied.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, Dict, Iterator, Optional, Union

import numpy as np

from . import _core
from ._yaml import Overrides, dump_mapping, override_strings

__all__ = ["simulate", "SimulationResult", "Log", "load_scenario", "scenario_config", "ScenarioLike"]

ScenarioLike = Union[str, "os.PathLike[str]", Mapping, _core.ScenarioConfig]


def load_scenario(path: Union[str, "os.PathLike[str]"], overrides: Overrides = None) -> _core.ScenarioConfig:
    """Load and validate a scenario YAML file.

    ``overrides`` are applied before validation like the CLI's ``--set``: a
    dict ``{"controller.gains.k_y": 5}``, a list of ``"KEY=VALUE"`` strings,
    or one such string. Raises :class:`backstep.ConfigError` (a ValueError).
    """
    return _core.load_scenario(os.fspath(path), override_strings(overrides))


def scenario_config(scenario: ScenarioLike, overrides: Overrides = None) -> _core.ScenarioConfig:
    """A validated ScenarioConfig from a path, a dict or a ScenarioConfig (copied)."""
    if isinstance(scenario, _core.ScenarioConfig):
        if override_strings(overrides):
            raise ValueError("overrides apply to a scenario file or dict; for a ScenarioConfig set its fields "
                             "directly (e.g. cfg.controller.backstepping.gains.k_y = 5)")
        return scenario.copy()
    if isinstance(scenario, (str, os.PathLike)):
        return load_scenario(scenario, overrides)
    if isinstance(scenario, Mapping):
        data = dict(scenario)
        data.setdefault("name", "scenario")
        # The C++ loader validates the dict exactly as it would a file; relative
        # paths inside (robot:, trajectory.csv:) are relative to the working directory.
        return _core.load_scenario_string(dump_mapping(data), "<dict>", override_strings(overrides), "")
    raise TypeError(f"scenario: expected a YAML path, a dict or a ScenarioConfig, not {type(scenario).__name__}")


class Log(Mapping):
    """The log of a run: column name -> 1-D numpy array (read-only views into one buffer).

    ``log["x"]``, ``log["tau_r"]``, ...; the names are ``backstep.log_column_names``
    in order, ``log.array`` is the whole (rows x 31) array, ``log.units`` the SI units.
    """

    __slots__ = ("_array", "_columns")

    def __init__(self, array: np.ndarray):
        self._array = array
        self._columns = {name: array[:, i] for i, name in enumerate(_core.log_column_names)}

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError(f"{name!r}: no such log column; columns are {', '.join(_core.log_column_names)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    @property
    def array(self) -> np.ndarray:
        """All columns as one read-only (rows x 31) array (a view of the run's buffer)."""
        return self._array

    @property
    def rows(self) -> int:
        return int(self._array.shape[0])

    @property
    def units(self) -> Mapping:
        return _UNITS

    def __repr__(self) -> str:
        return f"<backstep.Log: {self.rows} rows x {len(self)} columns ({self._array.dtype})>"


_UNITS = MappingProxyType(dict(zip(_core.log_column_names, _core.log_column_units)))


class SimulationResult:
    """What simulate() returns.

    - ``log``: :class:`Log`, column name -> 1-D array (views into one buffer, read-only)
    - ``units``: column name -> SI unit
    - ``metrics``: the metrics, keys as in the CLI's metrics.json ``"metrics"`` object
      (``reach_time_s`` is None when the error never settled)
    - ``metrics_document``: the whole metrics.json document (scenario, controller, scalar,
      control_period_s, metrics, faults)
    - ``scenario``, ``controller``: names; ``config``: the ScenarioConfig that ran;
      ``faults``: control periods whose controller step faulted
    - ``solver``, ``solve_seconds``: for nmpc, the solves' summary (count, failures, held
      periods, iterations, median and worst wall time) and every solve's wall time; else None
    """

    __slots__ = ("_run", "log", "units", "metrics", "metrics_document", "scenario", "controller", "config", "faults",
                 "solver", "solve_seconds")

    def __init__(self, run: Union[_core.ScenarioRun, _core.ScenarioRunFloat]):
        self._run = run  # owns the log buffer; the views keep it alive too
        self.log = Log(run.log)
        self.units = _UNITS
        self.metrics_document: Dict[str, Any] = json.loads(run.metrics_json())
        self.metrics: Dict[str, Any] = self.metrics_document["metrics"]
        self.scenario: str = run.scenario
        self.controller: str = run.controller
        self.config: _core.ScenarioConfig = run.config
        self.faults: int = run.faults
        self.solver: Optional[Dict[str, Any]] = None
        self.solve_seconds: Optional[np.ndarray] = None

    @property
    def run(self) -> Union[_core.ScenarioRun, _core.ScenarioRunFloat]:
        """The C++ run behind this result (its log buffer is the one the arrays view)."""
        return self._run

    def write_log_csv(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """The log as the CLI's log.csv (bit-exact round trip)."""
        self._run.write_log_csv(os.fspath(path))

    def write_metrics_json(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """The metrics as the CLI's metrics.json."""
        with open(path, "w", encoding="utf-8") as f:
            f.write(self._run.metrics_json(2) + "\n")

    def __repr__(self) -> str:
        iae = self.metrics.get("position_iae_m_s")
        return (f"<SimulationResult {self.scenario!r} / {self.controller!r}: {self.log.rows} rows, "
                f"position IAE {iae:.4g} m s>" if isinstance(iae, float) else
                f"<SimulationResult {self.scenario!r} / {self.controller!r}: {self.log.rows} rows>")


def simulate(scenario: ScenarioLike, controller: Optional[str] = "fixed", overrides: Overrides = None, *,
             scalar: str = "double") -> SimulationResult:
    """Run one scenario with one controller in the C++ core.

    scenario:   a YAML path, a dict (validated by the C++ loader) or a ScenarioConfig
    controller: one of ``backstep.controller_types()``; None runs the scenario's own controller.type;
                "nmpc" runs the CasADi NMPC of backstep.nmpc in Python, driving the same C++ plant
    overrides:  like the CLI's ``--set``: ``{"controller.gains.k_y": 5}`` or ``["controller.gains.k_y=5"]``
    scalar:     "double" (default) or "float" (the core in single precision)

    Raises backstep.ConfigError for a bad file, YAML, key or value, and
    ValueError for an unknown controller or a parameter the core rejects.
    """
    cfg = scenario_config(scenario, overrides)
    if controller in _core.external_command_types():
        from .nmpc import simulate_nmpc

        return simulate_nmpc(cfg, scalar=scalar)
    if scalar == "double":
        run_type = _core.ScenarioRun
    elif scalar == "float":
        run_type = _core.ScenarioRunFloat
    else:
        raise ValueError(f"scalar = {scalar!r}: expected 'double' or 'float'")
    run = run_type(cfg, controller or "")
    run.run()
    return SimulationResult(run)
