"""Offline tuning of a controller's parameters: Optuna on the sweep's perturbed runs, trials on Dask.

    python -m backstep tune SCENARIO.yaml [...] --space SPACE.yaml --trials N --out DIR [--workers N]
           [--scheduler ADDRESS] [--sampler tpe|cmaes] [--resume | --restart] [--set KEY=VALUE ...]

- :mod:`.space` reads the tuning file (parameters, guard rails, run set, objective; docs/guide/tuning.md);
- :mod:`.objective` scores a trial on the run set (the sweep's plan, kernel and success criterion);
- :mod:`.study` runs the Optuna study in DIR on a Dask cluster (resumable);
- :mod:`.report` writes best.yaml (a scenario fragment), report.md and figures/.

Needs optuna and cmaes (``make tune-deps``) and the sweep's packages (``make sweep-deps``).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {"load_space": "space", "Space": "space", "wheel_margin": "space", "make_run_set": "objective",
            "score": "objective", "Score": "objective", "RunSet": "objective", "run_tune": "study",
            "TuneResult": "study", "TuneError": "study", "load_fragment": "report", "write_report": "report"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'backstep.tune' has no attribute {name!r}")
