"""DIR/report.md (and DIR/summary.json, DIR/figures/*.png) from a sweep's Parquet dataset.

Tables: success rate per controller x category with the robustness score,
IAE P50/P95, what made runs fail; figures: success against perturbation
magnitude per controller, a start-pose map of where each controller fails,
and per category with two grids the success over that grid; findings in
words, generated from the numbers.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, List, Optional

import numpy as np

from .analysis import Analysis, analyse
from .plan import Plan
from .spec import Category
from .store import read_results

__all__ = ["write_report", "render"]

FIGURES_DIR = "figures"


def _pct(x: float) -> str:
    if math.isnan(x):
        return "–"
    return f"{100 * x:.1f}" if 0 < x < 1 else f"{100 * x:.0f}"


def _num(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"


def _range(values: np.ndarray) -> str:
    values = values[np.isfinite(values)]
    if values.size == 0:
        return "–"
    lo, hi = float(values.min()), float(values.max())
    return f"{lo:.3g}" if lo == hi else f"{lo:.3g} to {hi:.3g}"


def _figures(out_dir: str, plan: Plan, an: Analysis) -> Dict[str, List[str]]:
    from .figures import grid_success_figure, save, start_pose_map_figure, success_vs_magnitude_figure

    fig_dir = os.path.join(out_dir, FIGURES_DIR)
    os.makedirs(fig_dir, exist_ok=True)
    out: Dict[str, List[str]] = {"magnitude": [], "start": [], "grid": []}
    out["magnitude"].append(save(success_vs_magnitude_figure(an, plan.spec),
                                 os.path.join(fig_dir, "success_vs_magnitude.png")))
    for cat in plan.spec.categories:
        if cat.sets_initial_pose():
            out["start"].append(save(start_pose_map_figure(an, plan.spec, cat),
                                     os.path.join(fig_dir, f"start_pose_map_{cat.name}.png")))
        grid = [p for p in cat.grid if len(p.args) > 1]
        if len(grid) >= 2:
            out["grid"].append(save(grid_success_figure(an, plan.spec, cat, grid[0].name, grid[1].name),
                                    os.path.join(fig_dir, f"grid_{cat.name}.png")))
    return {k: [os.path.relpath(p, out_dir) for p in v] for k, v in out.items()}


def _category_findings(an: Analysis, cat: Category) -> List[str]:
    """Who is most robust in a category, and from which magnitude each controller fails
    (controllers that fail in the same runs are named together)."""
    col = an.col
    best, rate = an.best(cat.name)
    if math.isnan(rate) or rate == 1 and len(best) == len(an.controllers):
        return []
    worst = min(an.controllers, key=lambda c: (an.cells[(c, cat.name)].rate, c))
    head = (f"**{cat.name}**: most robust {', '.join(best)} ({_pct(rate)} %)" +
            (f", least {worst} ({_pct(an.cells[(worst, cat.name)].rate)} %)" if worst not in best else ""))
    groups: Dict[tuple, List[str]] = {}
    for c in an.controllers:
        m = (col["controller"] == c) & (col["category"] == cat.name) & ~col["success"] & \
            np.asarray([e is None for e in col["error"]], dtype=bool)
        if m.any():
            groups.setdefault((tuple(col["case"][m]), ), []).append(c)
    fails = []
    for (cases,), names in groups.items():
        m = (col["controller"] == names[0]) & (col["category"] == cat.name) & np.isin(col["case"], cases)
        mags = col["magnitude"][m]
        who = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
        fails.append(f"{who} fail{'s' if len(names) == 1 else ''} {len(cases)} of "
                     f"{an.cells[(names[0], cat.name)].runs} runs{' (the same runs)' if len(names) > 1 else ''}, "
                     f"from {cat.label} {np.min(mags):.3g} (failures up to {np.max(mags):.3g})")
    return [head + ": " + "; ".join(fails) + "."]


def _initial_pose_findings(an: Analysis, cat: Category) -> List[str]:
    """Does 'zero tracking error regardless of initial position' hold? The claim is about the position error,
    so it holds for a controller whose every start converged; runs that failed another part of the sweep's
    criterion (a fault, a wheel saturated too long) are a second finding that names that part."""
    col = an.col
    in_cat = (col["category"] == cat.name) & np.asarray([e is None for e in col["error"]], dtype=bool)
    radius = next((p.name for p in cat.parameters if "radius" in p.name or "distance" in p.name), None)
    heading = next((p.name for p in cat.parameters if "heading" in p.name), None)
    tried = [f"{name} up to {np.nanmax(np.abs(col[f'p.{name}'][in_cat])):.3g}" for name in (radius, heading) if name]
    tol = cat.criterion.position_tolerance
    ran = [c for c in an.controllers if an.cells[(c, cat.name)].runs]
    broken = [c for c in ran if an.cells[(c, cat.name)].fail_position]
    converged = [c for c in ran if c not in broken]
    intro = (f"The paper's \"zero tracking error regardless of initial position\", over {int(in_cat.sum())} runs "
             f"of {cat.name}{' (' + ', '.join(tried) + ')' if tried else ''}: ")
    if not broken:
        out = [intro + f"**holds** for every controller: every start converged to within {tol:g} m."]
    else:
        parts = []
        for c in broken:
            m = in_cat & (col["controller"] == c)
            bad = m & ~col["pass_position"]
            where = [f"{name} {_range(col[f'p.{name}'][bad])}" for name in (heading, radius) if name]
            parts.append(f"{c} from {int(bad.sum())} of {int(m.sum())} starts" +
                         (f" ({'; '.join(where)})" if where else ""))
        out = [intro + f"**does not hold** for {', '.join(broken)} (the position error over the last 20 % of the "
               f"run not within {tol:g} m): " + "; ".join(parts) + "." +
               (f" It holds for {', '.join(converged)} (every start converged)." if converged else "")]
    other = _other_criteria(an, cat, in_cat, ran)
    if other:
        out.append(f"The sweep's criterion asks more than tracking in {cat.name}: " + "; ".join(other) + ".")
    return out


def _other_criteria(an: Analysis, cat: Category, in_cat: np.ndarray, controllers: List[str]) -> List[str]:
    """Per controller, the starts that failed the fault or the saturation part of the criterion (named), and
    how many of them converged all the same."""
    col, crit = an.col, cat.criterion
    out = []
    for c in controllers:
        cell = an.cells[(c, cat.name)]
        if not (cell.fail_faults or cell.fail_saturation):
            continue
        m = in_cat & (col["controller"] == c)
        failed = m & ~(col["pass_faults"] & col["pass_saturation"])
        tracked = int((failed & col["pass_position"]).sum())
        n, starts = int(failed.sum()), int(m.sum())
        why = []
        if cell.fail_saturation:
            why.append(f"{cell.fail_saturation} of {starts} starts failed the saturation criterion (a wheel "
                       f"saturated in more than {crit.max_saturated_fraction:.0%} of the periods)")
        if cell.fail_faults:
            limit = "no faulted period" if crit.max_faults == 0 else f"at most {crit.max_faults} faulted periods"
            why.append(f"{cell.fail_faults} of {starts} the fault criterion ({limit})")
        which = "every one of them" if tracked == n else f"{tracked} of those {n}"
        out.append(f"{c}: " + " and ".join(why) + f"; {which} converged to within {crit.position_tolerance:g} m")
    return out


def render(plan: Plan, an: Analysis, manifest: Optional[Dict[str, Any]], figures: Dict[str, List[str]]) -> str:
    spec = plan.spec
    ctrl, cats = an.controllers, an.categories
    L: List[str] = [f"# {spec.title}", ""]
    if spec.description:
        L += [spec.description.strip(), ""]
    sessions = (manifest or {}).get("sessions", [])
    runs_done = len(an.col["run"])
    L.append(f"{runs_done} runs: {len(spec.scenarios)} base scenarios ({', '.join(s.label for s in spec.scenarios)}) "
             f"× {len(ctrl)} controllers × {len(cats)} perturbation categories, seed {spec.seed} "
             f"(`{os.path.relpath(spec.path)}`).")
    if an.missing:
        L.append(f"**Incomplete: {an.missing} of {plan.runs} planned runs have no result yet** "
                 f"(`--resume` computes them).")
    if sessions:
        secs = sum(s.get("seconds", 0) for s in sessions)
        runs = sum(s.get("runs", 0) for s in sessions)
        last = sessions[-1]
        sim = {True: "the batched simulator", False: "simulate() in a loop", None: "?"}[last.get("batched_simulator")]
        L.append(f"Computed in {secs:.1f} s over {len(sessions)} session(s), {runs / secs if secs else 0:.1f} runs/s "
                 f"(last: {last.get('workers')} Dask workers, {sim}).")
    L += ["", "## Success criterion", "",
          f"A run succeeds when: {spec.criterion.describe()}. The position error is the true one "
          f"(`position_steady_state_max_m`, the max of √(e_x² + e_y²) over the last 20 % of the run).", ""]
    special = [c for c in spec.categories if c.criterion != spec.criterion]
    for c in special:
        L.append(f"- {c.name}: {c.criterion.describe()}.")
    if special:
        L.append("")

    L += ["## Success rate [%] per controller and category", "",
          "| controller | " + " | ".join(cats) + " | **robustness score** | worst category |",
          "|---|" + "---|" * len(cats) + "---|---|"]
    for c in sorted(ctrl, key=lambda c: -an.score[c] if not math.isnan(an.score[c]) else 1):
        rates = {k: an.cells[(c, k)].rate for k in cats}
        worst = min((k for k in cats if not math.isnan(rates[k])), key=lambda k: rates[k], default="–")
        worst = worst if worst != "–" and rates[worst] < 1 else "–"
        L.append(f"| {c} | " + " | ".join(_pct(rates[k]) for k in cats) +
                 f" | **{an.score[c]:.3f}** | {worst} |")
    L += ["", "Runs per cell: " + ", ".join(f"{k} {an.cells[(ctrl[0], k)].runs}" for k in cats) + ".", "",
          "The robustness score is the unweighted mean of a controller's per-category success rates, "
          "R = (1/|C|) Σ_c s_c ∈ [0, 1], as robustness leaderboards combine per-category scores: every category "
          "weighs the same whatever its number of runs.", ""]

    L += ["## Position IAE [m s], P50 / P95", "", "| controller | " + " | ".join(cats) + " | all |",
          "|---|" + "---|" * (len(cats) + 1)]
    for c in ctrl:
        L.append(f"| {c} | " + " | ".join(f"{_num(an.cells[(c, k)].iae_p50)} / {_num(an.cells[(c, k)].iae_p95)}"
                                          for k in cats) +
                 f" | {_num(an.overall[c].iae_p50)} / {_num(an.overall[c].iae_p95)} |")
    L += ["", "## Why runs failed", "", "| controller | runs | failed | not converged | faulted | saturated |",
          "|---|---|---|---|---|---|"]
    for c in ctrl:
        o = an.overall[c]
        L.append(f"| {c} | {o.runs} | {o.runs - o.successes} | {o.fail_position} | {o.fail_faults} | "
                 f"{o.fail_saturation} |")
    L += ["", "(A failed run may fail more than one part of the criterion.)", ""]

    L += ["## Figures", ""]
    for p in figures.get("magnitude", []):
        L += ["Success rate against the size of each perturbation, per controller "
              "(grids: every value; distributions: quantile bins at their median):", "", f"![success]({p})", ""]
    for p in figures.get("start", []):
        L += ["Where each controller fails from (start poses relative to the reference's start):", "",
              f"![start poses]({p})", ""]
    for p in figures.get("grid", []):
        L += [f"![grid]({p})", ""]

    L += ["## Findings", ""]
    ranked = sorted(ctrl, key=lambda c: -an.score[c] if not math.isnan(an.score[c]) else 1)
    L.append(f"- Most robust overall: **{ranked[0]}** (score {an.score[ranked[0]]:.3f}); ranking "
             + ", ".join(f"{c} {an.score[c]:.3f}" for c in ranked) + ".")
    for cat in spec.categories:
        if cat.sets_initial_pose():
            for line in _initial_pose_findings(an, cat):
                L.append(f"- {line}")
    for cat in spec.categories:
        for line in _category_findings(an, cat):
            L.append(f"- {line}")
    perfect = [k for k in cats if all(an.cells[(c, k)].runs and an.cells[(c, k)].rate == 1 for c in ctrl)]
    if perfect:
        L.append(f"- Every controller met the criterion in every run of: {', '.join(perfect)}.")
    L.append("")

    if an.errors:
        L += ["## Runs the core rejected", "", f"{len(an.errors)} runs could not be made (left out of the rates):", ""]
        for run, c, k, e in an.errors[:10]:
            L.append(f"- run {run} ({c}, {k}): {e}")
        if len(an.errors) > 10:
            L.append(f"- ... and {len(an.errors) - 10} more (column `error` of the dataset)")
        L.append("")

    L += ["## Categories", "", "| category | parameters | overrides | cases per scenario |", "|---|---|---|---|"]
    for cat in spec.categories:
        params = "; ".join(f"{p.name}: {p.describe()}" for p in cat.parameters)
        ov = "; ".join(f"`{k}`: {_template(v)}" for k, v in cat.overrides.items())
        extra = f" × {cat.samples} draws" if cat.samples > 1 else ""
        L.append(f"| {cat.name}{' (' + cat.description + ')' if cat.description else ''} | {params}{extra} | "
                 f"{ov} | {cat.cases_per_scenario()} |")
    L += ["", "## Data", "",
          f"One row per run in `{os.path.join('runs', 'part-*.parquet')}` (every input: scenario, controller, "
          "category, parameters `p.*`, start pose, the overrides as JSON, the seed; every metric; `success` and "
          "its parts). Read it with `pyarrow.dataset.dataset(DIR + '/runs')` or pandas `read_parquet`.", "",
          f"Reproduce: `python -m backstep sweep {os.path.relpath(spec.path)} --out DIR`.", ""]
    return "\n".join(L)


def _template(v: Any) -> str:
    from .expressions import Expression

    if isinstance(v, Expression):
        return v.text
    if isinstance(v, list):
        return "[" + ", ".join(_template(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_template(x)}" for k, x in v.items()) + "}"
    return f"{v}"


def summary(plan: Plan, an: Analysis) -> Dict[str, Any]:
    def clean(x: float) -> Optional[float]:
        return None if x is None or (isinstance(x, float) and math.isnan(x)) else x

    return {
        "title": plan.spec.title, "sweep_file": plan.spec.path, "seed": plan.spec.seed, "fingerprint": plan.fingerprint,
        "runs": len(an.col["run"]), "planned_runs": plan.runs, "criterion": plan.spec.criterion.to_dict(),
        "score": {c: clean(an.score[c]) for c in an.controllers},
        "success_rate": {c: {k: clean(an.cells[(c, k)].rate) for k in an.categories} for c in an.controllers},
        "iae_p50": {c: {k: clean(an.cells[(c, k)].iae_p50) for k in an.categories} for c in an.controllers},
        "iae_p95": {c: {k: clean(an.cells[(c, k)].iae_p95) for k in an.categories} for c in an.controllers},
        "runs_per_cell": {c: {k: an.cells[(c, k)].runs for k in an.categories} for c in an.controllers},
        "errors": len(an.errors),
    }


def write_report(out_dir: str, plan: Plan, manifest: Optional[Dict[str, Any]] = None, figures: bool = True) -> str:
    """Write DIR/report.md, DIR/summary.json and DIR/figures/; returns the report's path."""
    table = read_results(out_dir)
    an = analyse(table, [c.label for c in plan.spec.controllers], [c.name for c in plan.spec.categories], plan.runs)
    figs = _figures(out_dir, plan, an) if figures else {}
    path = os.path.join(out_dir, "report.md")
    with open(path, "w", encoding="utf-8") as f:
        f.write(render(plan, an, manifest, figs))
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(summary(plan, an), f, indent=2)
        f.write("\n")
    return path
