"""Robustness sweeps: thousands of perturbed runs on Dask, a Parquet dataset, a report.

    python -m backstep sweep config/sweeps/robustness.yaml --out DIR [--workers N] [--scheduler ADDRESS]

- :mod:`.spec` reads a sweep file (scenarios, controllers, perturbation
  categories, the success criterion); the format is config/sweeps/README.md.
- :mod:`.plan` expands it into runs with their seeds and batches.
- :mod:`.kernel` runs a batch on a worker (the batched simulator when present).
- :mod:`.engine` runs the batches on a Dask cluster; :mod:`.store` writes them.
- :mod:`.report` writes report.md from the dataset (:mod:`.analysis`, :mod:`.figures`).

Needs dask[distributed], pyarrow and tqdm (``make sweep-deps``).
"""

from __future__ import annotations

import importlib
from typing import Any

# Names -> the module that defines them, imported on first use: a worker that
# unpickles kernel.run_batch imports the kernel alone (not Dask's client side,
# pyarrow or matplotlib).
_EXPORTS = {"load_sweep": "spec", "SweepSpec": "spec", "make_plan": "plan", "Plan": "plan", "run_sweep": "engine",
            "local_cluster": "engine", "SweepResult": "engine", "SweepError": "engine"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'backstep.sweep' has no attribute {name!r}")
