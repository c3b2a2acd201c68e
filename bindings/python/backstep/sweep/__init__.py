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

from .engine import SweepError, SweepResult, local_cluster, run_sweep
from .plan import Plan, make_plan
from .spec import SweepSpec, load_sweep

__all__ = ["load_sweep", "make_plan", "run_sweep", "local_cluster", "SweepSpec", "Plan", "SweepResult",
           "SweepError"]
