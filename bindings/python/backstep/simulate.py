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
from typing import TYPE_CHECKING, Any, Dict, Iterator, List, Optional, Sequence, Union

import numpy as np

from . import _core
from ._yaml import Overrides, dump_mapping, override_strings

if TYPE_CHECKING:
    import pandas

__all__ = ["simulate", "SimulationResult", "Log", "load_scenario", "scenario_config", "ScenarioLike"]

ScenarioLike = Union[str, "os.PathLike[str]", Mapping, _core.ScenarioConfig]


def load_scenario(path: Union[str, "os.PathLike[str]"], overrides: Overrides = None, *,
                  overrides_name: str = "overrides") -> _core.ScenarioConfig:
    """Load and validate a scenario YAML file.

    ``overrides`` are applied before validation like the CLI's ``--set``: a
    dict ``{"controller.gains.k_y": 5}``, a list of ``"KEY=VALUE"`` strings,
    or one such string. An error in one names ``overrides_name`` where a file
    error names the file (``overrides: controller.gains.k_yy: unknown key ...``;
    the command line passes ``"--set"``). Raises :class:`backstep.ConfigError`
    (a ValueError).
    """
    return _core.load_scenario(os.fspath(path), override_strings(overrides), overrides_name)


def scenario_config(scenario: ScenarioLike, overrides: Overrides = None, *,
                    overrides_name: str = "overrides") -> _core.ScenarioConfig:
    """A validated ScenarioConfig from a path, a dict or a ScenarioConfig (copied);
    ``overrides`` and ``overrides_name`` as for :func:`load_scenario`."""
    if isinstance(scenario, _core.ScenarioConfig):
        if override_strings(overrides):
            raise ValueError("overrides apply to a scenario file or dict; for a ScenarioConfig set its fields "
                             "directly (e.g. cfg.controller.backstepping.gains.k_y = 5)")
        return scenario.copy()
    if isinstance(scenario, (str, os.PathLike)):
        return load_scenario(scenario, overrides, overrides_name=overrides_name)
    if isinstance(scenario, Mapping):
        data = dict(scenario)
        data.setdefault("name", "scenario")
        # The C++ loader validates the dict exactly as it would a file; relative
        # paths inside (robot:, trajectory.csv:) are relative to the working directory.
        return _core.load_scenario_string(dump_mapping(data), "<dict>", override_strings(overrides), "",
                                          overrides_name)
    raise TypeError(f"scenario: expected a YAML path, a dict or a ScenarioConfig, not {type(scenario).__name__}")


class Log(Mapping):
    """The log of a run: column name -> 1-D numpy array (read-only views into one buffer).

    ``log["x"]``, ``log["tau_r"]``, ...; the names are ``backstep.log_column_names``
    in order, ``log.array`` is the whole (rows x 31) array, ``log.units`` the SI units.
    A loop outside the core (backstep.mujoco) adds columns after those.
    """

    __slots__ = ("_array", "_columns", "_units")

    def __init__(self, array: np.ndarray, extra: Optional[np.ndarray] = None, extra_names: Sequence[str] = (),
                 extra_units: Sequence[str] = ()):
        self._array = array
        self._columns = {name: array[:, i] for i, name in enumerate(_core.log_column_names)}
        self._units = _UNITS
        if extra_names:
            self._columns.update({name: extra[:, i] for i, name in enumerate(extra_names)})
            self._units = MappingProxyType({**_UNITS, **dict(zip(extra_names, extra_units))})

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError(f"{name!r}: no such log column; columns are {', '.join(self._columns)}") from None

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
        """The number of rows (control periods logged)."""
        return int(self._array.shape[0])

    @property
    def units(self) -> Mapping:
        """The SI unit of each column, by name (``log.units["v"] == "m/s"``)."""
        return self._units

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
    - ``engine``: what stood in the plant's place ("" for the core's plant, e.g. "mujoco 4.0.1")
    - ``warnings``: what the run's loop said of it (backstep.mujoco's on_mismatch="warn"); else []
    - ``to_pandas()``: the log as a DataFrame; ``plot()``: the paper's figures;
      ``to_mcap(path)``: the run for Foxglove; ``write_log_csv``, ``write_metrics_json``: as the CLI
    """

    __slots__ = ("_run", "log", "units", "metrics", "metrics_document", "scenario", "controller", "config", "faults",
                 "solver", "solve_seconds", "engine", "warnings")

    def __init__(self, run: Union[_core.ScenarioRun, _core.ScenarioRunFloat, _core.RecordedRun]):
        self._run = run  # owns the log buffer; the views keep it alive too
        self.engine: str = getattr(run, "engine", "")
        extra = getattr(run, "extra_columns", ())  # a RecordedRun's columns beyond the core's
        self.log = Log(run.log, run.extra_log, extra, run.extra_units) if extra else Log(run.log)
        self.units = self.log.units
        self.metrics_document: Dict[str, Any] = json.loads(run.metrics_json())
        self.metrics: Dict[str, Any] = self.metrics_document["metrics"]
        self.scenario: str = run.scenario
        self.controller: str = run.controller
        self.config: _core.ScenarioConfig = run.config
        self.faults: int = run.faults
        self.solver: Optional[Dict[str, Any]] = None
        self.solve_seconds: Optional[np.ndarray] = None
        self.warnings: List[str] = []

    @property
    def run(self) -> Union[_core.ScenarioRun, _core.ScenarioRunFloat, _core.RecordedRun]:
        """The C++ run behind this result (its log buffer is the one the arrays view)."""
        return self._run

    def write_log_csv(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """The log as the CLI's log.csv (bit-exact round trip)."""
        self._run.write_log_csv(os.fspath(path))

    def write_metrics_json(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """The metrics as the CLI's metrics.json (with a "warnings" list when the run has any)."""
        text = self._run.metrics_json(2)
        if self.warnings:
            text = json.dumps({**json.loads(text), "warnings": list(self.warnings)}, indent=2)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text + "\n")

    def to_pandas(self) -> "pandas.DataFrame":
        """The log as a pandas DataFrame indexed by time ``t`` [s], one column per
        other log column (a copy; ``status`` as the controller's Status bits, uint32).

        ``df.attrs`` holds ``units`` (column -> SI unit), ``scenario``, ``controller``
        and ``metrics``. Needs pandas (``pip install pandas``, or the extra
        ``pip install 'backstep[pandas]'``); raises ImportError saying so without it.
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("SimulationResult.to_pandas() needs pandas, which is not installed: "
                              "pip install pandas (or pip install 'backstep[pandas]')", name="pandas") from None
        columns: Dict[str, np.ndarray] = {}
        for name in self.log:
            if name == "t":
                continue
            col = np.array(self.log[name])  # a writable copy: the log's views are read-only
            columns[name] = col.astype(np.uint32) if name == "status" else col
        df = pd.DataFrame(columns, index=pd.Index(np.array(self.log["t"]), name="t"))
        df.attrs.update(units=dict(self.units), scenario=self.scenario, controller=self.controller,
                        metrics=dict(self.metrics))
        return df

    def plot(self, which: Optional[str] = None, *, others: Sequence["SimulationResult"] = (),
             save: Optional[Union[str, "os.PathLike[str]"]] = None, subtitle: Optional[str] = None) -> Any:
        """The paper's figures of this run (:mod:`backstep.figures`), as matplotlib Figures.

        - ``which``: one of ``backstep.figures.FIGURE_NAMES`` ("path", "states", "errors", "velocities",
          "velocity_errors", "torques", "gains"): that Figure; None (default): all seven, a dict
          name -> Figure;
        - ``others``: more results (e.g. other controllers on the same scenario) drawn in the same axes;
        - ``save``: a directory: also write the figures there as PNG (``fig1_path.png``, ...).
        """
        from .figures import plot_results

        return plot_results([self, *others], which, directory=save, subtitle=subtitle)

    def to_mcap(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write the run as an MCAP file that replays in Foxglove (:mod:`backstep.mcap_log`):
        the robot's and the reference's poses (foxglove.FrameTransforms, foxglove.PoseInFrame),
        the reference path (foxglove.SceneUpdate), and commands, velocities, errors, wheel
        torques, gains and status as JSON messages, one per control period at its time t.
        Needs the ``mcap`` extra: ``pip install 'backstep[mcap]'``."""
        from .mcap_log import write_mcap

        write_mcap(self, path)

    def __repr__(self) -> str:
        iae = self.metrics.get("position_iae_m_s")
        return (f"<SimulationResult {self.scenario!r} / {self.controller!r}: {self.log.rows} rows, "
                f"position IAE {iae:.4g} m s>" if isinstance(iae, float) else
                f"<SimulationResult {self.scenario!r} / {self.controller!r}: {self.log.rows} rows>")


def simulate(scenario: ScenarioLike, controller: Optional[str] = "fixed", overrides: Overrides = None, *,
             scalar: str = "double") -> SimulationResult:
    """Run one scenario with one controller in the C++ core.

    - ``scenario``: a YAML path, a dict (validated by the C++ loader) or a ScenarioConfig;
    - ``controller``: one of ``backstep.controller_types()``; None runs the scenario's own
      controller.type; "nmpc" runs the CasADi NMPC of backstep.nmpc in Python, driving the same C++ plant;
    - ``overrides``: like the CLI's ``--set``: ``{"controller.gains.k_y": 5}`` or
      ``["controller.gains.k_y=5"]``;
    - ``scalar``: "double" (default) or "float" (the core in single precision).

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
