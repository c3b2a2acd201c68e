"""The numbers of a sweep's report: success rates, the robustness score, IAE percentiles, where runs fail.

The robustness score of a controller is the unweighted mean of its success
rates over the perturbation categories,

    R = (1 / |C|) * sum over categories c of  s_c,   s_c = successful runs / runs of c,

in [0, 1] (1: every run of every category met the criterion). As robustness
leaderboards combine per-category (per-corruption) scores, every category
weighs the same whatever its number of runs, so a study cannot raise a score
by adding easy runs to one category. Runs the core could not make (an
``error``) are left out of s_c and listed in the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Sequence, Tuple

import numpy as np
import pyarrow as pa

__all__ = ["Analysis", "analyse", "columns", "magnitude_curve", "wrap_angle"]

IAE = "position_iae_m_s"


def columns(table: pa.Table) -> Dict[str, np.ndarray]:
    """The table as numpy columns (strings as object arrays)."""
    out = {}
    for name in table.column_names:
        col = table.column(name)
        if pa.types.is_string(col.type) or pa.types.is_large_string(col.type):
            out[name] = np.asarray(col.to_pylist(), dtype=object)
        else:
            out[name] = col.to_numpy(zero_copy_only=False)
    return out


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@dataclass
class Cell:
    runs: int
    successes: int
    iae_p50: float
    iae_p95: float
    fail_position: int
    fail_faults: int
    fail_saturation: int

    @property
    def rate(self) -> float:
        return self.successes / self.runs if self.runs else math.nan


@dataclass
class Analysis:
    controllers: List[str]
    categories: List[str]
    cells: Dict[Tuple[str, str], Cell]
    score: Dict[str, float]
    overall: Dict[str, Cell]
    errors: List[Tuple[int, str, str, str]]  # run, controller, category, message
    missing: int  # planned runs without a row (an unfinished sweep)
    col: Dict[str, np.ndarray] = field(repr=False)

    def best(self, category: str) -> Tuple[List[str], float]:
        rates = {c: self.cells[(c, category)].rate for c in self.controllers}
        top = max((r for r in rates.values() if not math.isnan(r)), default=math.nan)
        return [c for c, r in rates.items() if r == top], top


def _cell(col: Dict[str, np.ndarray], mask: np.ndarray) -> Cell:
    valid = mask & np.asarray([e is None for e in col["error"]], dtype=bool)
    iae = col[IAE][valid]
    iae = iae[np.isfinite(iae)]
    fails = valid & ~col["success"]
    return Cell(int(valid.sum()), int((valid & col["success"]).sum()),
                float(np.percentile(iae, 50)) if iae.size else math.nan,
                float(np.percentile(iae, 95)) if iae.size else math.nan,
                int((fails & ~col["pass_position"]).sum()), int((fails & ~col["pass_faults"]).sum()),
                int((fails & ~col["pass_saturation"]).sum()))


def analyse(table: pa.Table, controllers: Sequence[str], categories: Sequence[str], planned_runs: int) -> Analysis:
    col = columns(table)
    cells: Dict[Tuple[str, str], Cell] = {}
    score: Dict[str, float] = {}
    overall: Dict[str, Cell] = {}
    for c in controllers:
        is_c = col["controller"] == c
        rates = []
        for cat in categories:
            cell = _cell(col, is_c & (col["category"] == cat))
            cells[(c, cat)] = cell
            if cell.runs:
                rates.append(cell.rate)
        score[c] = float(np.mean(rates)) if rates else math.nan
        overall[c] = _cell(col, is_c)
    errors = [(int(r), str(c), str(k), str(e)) for r, c, k, e in
              zip(col["run"], col["controller"], col["category"], col["error"]) if e is not None]
    return Analysis(list(controllers), list(categories), cells, score, overall, errors,
                    planned_runs - len(col["run"]), col)


def magnitude_curve(magnitude: np.ndarray, success: np.ndarray, max_levels: int = 15,
                    bins: int = 8) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Success rate against magnitude: (x, rate, runs). Distinct values when there are few
    (a grid), otherwise quantile bins (a distribution) at their median magnitude."""
    magnitude = np.asarray(magnitude, dtype=np.float64)
    success = np.asarray(success, dtype=bool)
    keep = np.isfinite(magnitude)
    magnitude, success = magnitude[keep], success[keep]
    if magnitude.size == 0:
        return np.array([]), np.array([]), np.array([])
    levels = np.unique(magnitude)
    if levels.size <= max_levels:
        idx = np.searchsorted(levels, magnitude)
        x = levels
    else:
        edges = np.unique(np.quantile(magnitude, np.linspace(0, 1, bins + 1)))
        idx = np.clip(np.searchsorted(edges, magnitude, side="right") - 1, 0, edges.size - 2)
        x = np.array([np.median(magnitude[idx == i]) if np.any(idx == i) else np.nan for i in range(edges.size - 1)])
    runs = np.bincount(idx, minlength=x.size)
    ok = np.bincount(idx, weights=success.astype(float), minlength=x.size)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = ok / runs
    keep = runs > 0
    return x[keep], rate[keep], runs[keep]
