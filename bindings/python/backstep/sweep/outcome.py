"""Whether a run succeeded: the sweep's criterion applied to its metrics."""

from __future__ import annotations

from typing import Dict, Optional, Sequence

import numpy as np

from .spec import Criterion

__all__ = ["judge", "STEADY_MAX"]

# The true position error's max over the steady window (the last 20 % of the run).
STEADY_MAX = "position_steady_state_max_m"


def judge(criterion: Criterion, metrics: Dict[str, np.ndarray], errors: Sequence[Optional[str]]) -> Dict[
        str, np.ndarray]:
    """Per run: pass_position, pass_faults, pass_saturation and success (all three, and the run was made)."""
    n = len(errors)
    made = np.asarray([e is None for e in errors], dtype=bool)
    with np.errstate(invalid="ignore"):
        position = np.asarray(metrics[STEADY_MAX], dtype=np.float64) < criterion.position_tolerance
        faults = np.ones(n, dtype=bool) if criterion.max_faults is None else \
            np.asarray(metrics["faults"]) <= criterion.max_faults
        saturation = np.ones(n, dtype=bool) if criterion.max_saturated_fraction is None else \
            np.asarray(metrics["saturated_fraction"], dtype=np.float64) <= criterion.max_saturated_fraction
    position &= made
    faults &= made
    saturation &= made
    return {"pass_position": position, "pass_faults": faults, "pass_saturation": saturation,
            "success": position & faults & saturation}
