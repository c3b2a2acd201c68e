"""backstep: real-time back-stepping control of a differential-drive robot.

The C++ core (include/backstep/) does every computation; this package
presents it. Everything of the extension ``backstep._core`` is re-exported
here (RobotParams, Plant, KanayamaController, WheelPd, make_controller,
ScenarioConfig, load_scenario, Status, ...), plus:

- :func:`simulate` -- one scenario x one controller, log as numpy views, metrics
- :func:`controller_types` -- the C++ controllers and nmpc (:mod:`backstep.nmpc`, CasADi, Python only)
- :func:`simulate_batch` -- many runs in one call (SIMD across runs), metrics as columns
- :mod:`backstep.figures` -- the paper's figures (x-y path, states, errors, ...)
- :mod:`backstep.compare` -- every scenario x controller x gain set, report.md
  (``python -m backstep compare config/paper.yaml --out out/paper``)
- :mod:`backstep.sweep` -- robustness sweeps on Dask, a Parquet dataset, report.md
  (``python -m backstep sweep config/sweeps/robustness.yaml --out out/sweep``)

Quick start::

    import backstep
    r = backstep.simulate("config/scenarios/circular.yaml", "fixed", {"controller.gains.k_y": 30})
    r.log["e_y"], r.units["e_y"], r.metrics["position_iae_m_s"]
"""

from . import _core
from ._core import *  # noqa: F401,F403  (the names are listed in _core.pyi)
from ._core import ConfigError, log_column_names, log_column_units
from .batch import BatchResult, simulate_batch
from .simulate import Log, SimulationResult, load_scenario, scenario_config, simulate


def controller_types() -> list:
    """Every controller simulate() runs: the C++ core's (``backstep._core.controller_types()``,
    which the CLI runs too) and those driven from Python (``external_command_types()``: nmpc)."""
    return list(_core.controller_types()) + list(_core.external_command_types())


__version__ = getattr(_core, "__version__", "0.0.0")

__all__ = sorted({name for name in dir(_core) if not name.startswith("_")} |
                 {"BatchResult", "Log", "SimulationResult", "load_scenario", "scenario_config", "simulate",
                  "simulate_batch"})

_SUBMODULES = ("figures", "compare", "report", "cli", "imperfections", "generalisation", "sweep", "nmpc")


def __getattr__(name: str):
    # backstep.figures, backstep.compare, ... on first use (matplotlib loads only then).
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'backstep' has no attribute {name!r}")
