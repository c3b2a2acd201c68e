"""What a tune leaves in DIR: the best parameters as a scenario fragment, report.md and its figures.

- ``best.yaml``: the best trial's parameters as flat scenario keys (``controller.gains.k_y: 23.1``), which
  ``backstep.load_scenario(path, overrides=load_fragment("best.yaml"))``, ``simulate(..., overrides=...)``
  and ``--set`` (one ``KEY=VALUE`` a line of ``best.set``) apply;
- ``report.md``: the setup, the best trial against the start points per category of the run set, the
  optimisation history, the parameters' importance (Optuna's PED-ANOVA, no scikit-learn needed), the
  Pareto front (``objective.mode: pareto``), why trials failed;
- ``figures/``: history.png, importance.png, categories.png, pareto.png (the comparison's style);
- ``summary.json``: every trial (number, state, parameters, score, failure reason).

The best trial: the feasible one (both floors met) of least mean IAE; when no trial is feasible, the one
of least penalised value. Pareto mode: on the front, the least ``w0 IAE/IAE_min + w1 effort/effort_min``.
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .objective import RunSet
from .space import Space

__all__ = ["write_report", "best_trial", "load_fragment", "fragment_text"]


def load_fragment(path: "str | os.PathLike[str]") -> Dict[str, Any]:
    """best.yaml as an overrides dict for load_scenario / simulate / simulate_batch."""
    import yaml

    with open(path, encoding="utf-8") as f:
        data = yaml.safe_load(f)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a map of scenario keys")
    return data


def _scored(study: Any) -> List[Any]:
    import optuna

    return [t for t in study.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.COMPLETE]


def best_trial(study: Any, space: Space) -> Optional[Any]:
    trials = _scored(study)
    if not trials:
        return None
    if space.objective.mode == "pareto":
        front = [t for t in study.best_trials]
        if not front:
            return None
        iae_min = min(t.values[0] for t in front) or 1.0
        eff_min = min(t.values[1] for t in front) or 1.0
        w = space.objective.weights
        return min(front, key=lambda t: (w[0] * t.values[0] / iae_min + w[1] * t.values[1] / eff_min, t.number))
    feasible = [t for t in trials if t.user_attrs.get("feasible")]
    pool = feasible or trials
    return min(pool, key=lambda t: (t.values[0], t.number))


def fragment_text(trial: Any, space: Space, study_dir: str) -> str:
    s = trial.user_attrs.get("score", {})
    lines = [f"# The best parameters of the tune in {study_dir} (trial {trial.number}, controller "
             f"{space.controller}):",
             f"# mean position IAE {s.get('iae', math.nan):.6g} m s, robustness score {s.get('success', math.nan):.4g}, "
             f"mean saturated fraction {s.get('saturation', math.nan):.4g} on its {s.get('runs', 0)} runs.",
             "# Flat scenario keys: backstep.simulate(scenario, overrides=backstep.tune.load_fragment(this file)),",
             "# or `--set KEY=VALUE` each (best.set)."]
    for k, v in trial.user_attrs["gains"].items():
        lines.append(f"{k}: {float(v)!r}")
    return "\n".join(lines) + "\n"


def _importance(study: Any, space: Space) -> Dict[str, float]:
    import optuna

    if len(_scored(study)) < 4 or len(space.params) < 2:
        return {}
    import warnings

    try:
        ev = optuna.importance.PedAnovaImportanceEvaluator()
        target = (lambda t: t.values[0]) if space.objective.mode == "pareto" else None
        with warnings.catch_warnings():  # (its note that a target is minimised: it is, the IAE)
            warnings.filterwarnings("ignore", message="PedAnovaImportanceEvaluator computes", category=UserWarning)
            return dict(optuna.importance.get_param_importances(study, evaluator=ev, target=target))
    except (ValueError, RuntimeError, ZeroDivisionError):
        return {}


def _rel(path: str) -> str:
    """A path as the report shows it: relative to the working directory when inside it."""
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{float(v):.{digits}g}"


def _figures(study: Any, space: Space, best: Any, starts: List[Any], importance: Dict[str, float],
             fig_dir: str) -> List[str]:
    import matplotlib
    from matplotlib.figure import Figure

    from ..figures import DPI, STYLE

    os.makedirs(fig_dir, exist_ok=True)
    out = []
    trials = _scored(study)
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(7.5, 4.0), dpi=DPI, layout="constrained")
        ax = fig.subplots()
        xs = [t.number for t in trials]
        ys = [t.values[0] for t in trials]
        feas = [bool(t.user_attrs.get("feasible", True)) for t in trials]
        ax.scatter([x for x, f in zip(xs, feas) if f], [y for y, f in zip(ys, feas) if f], s=12, color="#1f77b4",
                   label="trial (floors met)")
        if not all(feas):
            ax.scatter([x for x, f in zip(xs, feas) if not f], [y for y, f in zip(ys, feas) if not f], s=12,
                       color="#d62728", marker="x", label="trial (a floor missed)")
        if space.objective.mode == "iae" and trials:
            run, bx, by = math.inf, [], []
            for t in sorted(trials, key=lambda t: t.number):
                if t.user_attrs.get("feasible") and t.values[0] < run:
                    run = t.values[0]
                if math.isfinite(run):
                    bx.append(t.number)
                    by.append(run)
            ax.step(bx, by, where="post", color="black", linewidth=1.4, label="best so far")
        ax.set_yscale("log")
        ax.set_xlabel("trial")
        ax.set_ylabel("mean position IAE [m s]" + (" (penalised)" if space.objective.mode == "iae" else ""))
        ax.set_title("Optimisation history")
        ax.legend(frameon=False)
        fig.savefig(os.path.join(fig_dir, "history.png"))
        out.append("history.png")

        if importance:
            fig = Figure(figsize=(7.0, 0.5 + 0.45 * len(importance)), dpi=DPI, layout="constrained")
            ax = fig.subplots()
            names = list(importance)[::-1]
            ax.barh(names, [importance[n] for n in names], color="#1f77b4")
            ax.set_xlabel("importance (PED-ANOVA)")
            ax.set_title("Which parameters matter")
            fig.savefig(os.path.join(fig_dir, "importance.png"))
            out.append("importance.png")

        if best is not None and best.user_attrs.get("score", {}).get("per_category"):
            cats = list(best.user_attrs["score"]["per_category"])
            fig = Figure(figsize=(max(6.0, 0.6 * len(cats) + 2), 3.8), dpi=DPI, layout="constrained")
            ax = fig.subplots()
            rows = [("best", best)] + [(f"start: {t.user_attrs['start']}", t) for t in starts]
            width = 0.8 / len(rows)
            for i, (label, t) in enumerate(rows):
                pc = t.user_attrs.get("score", {}).get("per_category") or {}
                ax.bar(np.arange(len(cats)) + i * width, [100 * pc.get(c, np.nan) for c in cats], width,
                       label=label)
            ax.set_xticks(np.arange(len(cats)) + 0.4 - width / 2, cats, rotation=35, ha="right")
            ax.set_ylabel("success [%]")
            ax.set_ylim(0, 105)
            ax.set_title("Success rate per category of the run set")
            ax.legend(frameon=False, ncols=len(rows))
            fig.savefig(os.path.join(fig_dir, "categories.png"))
            out.append("categories.png")

        if space.objective.mode == "pareto" and trials:
            fig = Figure(figsize=(6.5, 4.5), dpi=DPI, layout="constrained")
            ax = fig.subplots()
            ax.scatter([t.values[0] for t in trials], [t.values[1] for t in trials], s=10, color="#aaaaaa",
                       label="trial")
            front = sorted(study.best_trials, key=lambda t: t.values[0])
            ax.plot([t.values[0] for t in front], [t.values[1] for t in front], "o-", color="#d62728",
                    markersize=4, label="Pareto front")
            if best is not None:
                ax.scatter([best.values[0]], [best.values[1]], s=80, facecolors="none", edgecolors="black",
                           label="chosen (weights)")
            ax.set_xlabel("mean position IAE [m s]")
            ax.set_ylabel("mean control effort [N² m² s]")
            ax.set_title("IAE against effort")
            ax.legend(frameon=False)
            fig.savefig(os.path.join(fig_dir, "pareto.png"))
            out.append("pareto.png")
    return out


def write_report(study: Any, space: Space, runs: RunSet, out_dir: str, targets: Sequence[str],
                 overrides: Mapping[str, Any], session: Optional[Dict[str, Any]] = None,
                 figures: bool = True) -> Tuple[str, Optional[str]]:
    """report.md, best.yaml, best.set, summary.json and figures/ in out_dir; (report path, best.yaml path)."""
    import optuna

    S = optuna.trial.TrialState
    all_trials = study.get_trials(deepcopy=False)
    done = _scored(study)
    failed = [t for t in all_trials if t.state == S.FAIL]
    best = best_trial(study, space)
    starts = [t for t in done if "start" in t.user_attrs]
    seen = set()
    starts = [t for t in starts if not (t.user_attrs["start"] in seen or seen.add(t.user_attrs["start"]))]
    best_path = None
    if best is not None:
        best_path = os.path.join(out_dir, "best.yaml")
        with open(best_path, "w", encoding="utf-8") as f:
            f.write(fragment_text(best, space, out_dir))
        with open(os.path.join(out_dir, "best.set"), "w", encoding="utf-8") as f:
            f.write("".join(f"{k}={float(v)!r}\n" for k, v in best.user_attrs["gains"].items()))
    importance = _importance(study, space)
    figs = _figures(study, space, best, starts, importance, os.path.join(out_dir, "figures")) if figures else []

    o = space.objective
    L: List[str] = [f"# Tune: {space.controller}", ""]
    L.append(f"Tuning file `{_rel(space.path)}`; tuned for "
             + ", ".join(f"`{_rel(t)}`" for t in targets)
             + (f" with {', '.join(f'{k} = {v}' for k, v in overrides.items())}" if overrides else "") + ".")
    L.append(f"Each trial: {runs.runs} runs ({len(runs.groups)} scenarios x the categories "
             f"{', '.join(runs.categories)} of `{_rel(space.runs.sweep)}`), the same runs for every "
             f"trial.")
    if o.mode == "iae":
        L.append(f"Objective: mean position IAE, subject to a robustness score (mean category success rate) >= "
                 f"{o.min_success:g} and a mean saturated fraction <= {o.max_saturation:g} (a trial missing one "
                 f"is told IAE x (1 + 10 x shortfall) and is never the best while a feasible one exists).")
    else:
        L.append(f"Objectives: mean position IAE and mean control effort (the Pareto front); the best is the "
                 f"front's least {o.weights[0]:g} IAE/IAE_min + {o.weights[1]:g} effort/effort_min.")
    L.append(f"Guard rails: K > 0, K_theta >= 2 x {space.min_damping:g} sqrt(K_y), the wheel loop's gain "
             f"margin >= {space.margin:g} (docs/guide/tuning.md).")
    n_guard = sum(1 for t in failed if str(t.user_attrs.get("fail_reason", "")).startswith("guard rail"))
    L.append(f"Trials: {len(all_trials)} ({len(done)} scored, {len(failed)} failed"
             + (f", {n_guard} of them by the guard rail" if n_guard else "") + ")"
             + (f"; this session {session['trials']} trials in {session['seconds']:.1f} s on "
                f"{session['workers']} workers" if session and session.get("trials") else "") + ".")
    L.append("")
    L.append("## The best")
    L.append("")
    if best is None:
        L.append("No trial was scored.")
    else:
        L.append(f"Trial {best.number}" + ("" if best.user_attrs.get("feasible", True) else
                                          " (no trial met both floors: the least penalised)") +
                 f": `{os.path.basename(best_path)}` (`backstep.tune.load_fragment`, or `--set` each line of "
                 f"`best.set`).")
        L.append("")
        cols = [("best", best)] + [(f"start: {t.user_attrs['start']}", t) for t in starts]
        L.append("| | " + " | ".join(c for c, _ in cols) + " |")
        L.append("|---|" + "---|" * len(cols))
        for p in space.params:
            L.append(f"| `{p.key}` | " + " | ".join(_fmt(t.user_attrs['gains'].get(p.key)) for _, t in cols) + " |")
        for key, label, scale in (("iae", "mean position IAE [m s]", 1), ("effort", "mean effort [N² m² s]", 1),
                                  ("success", "robustness score [%]", 100),
                                  ("saturation", "mean saturated fraction [%]", 100)):
            L.append(f"| {label} | " + " | ".join(_fmt(scale * t.user_attrs['score'].get(key, math.nan))
                                                 for _, t in cols) + " |")
        for c in runs.categories:
            L.append(f"| success: {c} [%] | " + " | ".join(
                _fmt(100 * (t.user_attrs['score'].get('per_category') or {}).get(c, math.nan), 3) for _, t in cols)
                + " |")
    L.append("")
    L.append("## History")
    L.append("")
    if "history.png" in figs:
        L.append("![history](figures/history.png)")
        L.append("")
    if done:
        ordered = sorted(done, key=lambda t: t.number)
        marks = sorted({min(len(ordered), n) for n in (1, 10, 25, 50, 100, 200, 500, len(ordered))})
        L.append("| trials scored | best mean IAE so far [m s] |")
        L.append("|---|---|")
        for n in marks:
            pool = [t for t in ordered[:n] if t.user_attrs.get("feasible", True)] or ordered[:n]
            L.append(f"| {n} | {_fmt(min(t.values[0] for t in pool))} |")
        L.append("")
    if failed:
        reasons = Counter(str(t.user_attrs.get("fail_reason", "?")).split(":")[0] for t in failed)
        L.append("Failed trials: " + "; ".join(f"{n} x {r}" for r, n in reasons.most_common()) + ".")
        L.append("")
    L.append("## Parameter importance")
    L.append("")
    if importance:
        L.append("PED-ANOVA (`optuna.importance.PedAnovaImportanceEvaluator`: how much a parameter's distribution "
                 "in the best 10 % of the trials differs from all of them):")
        L.append("")
        L.append("| parameter | importance |")
        L.append("|---|---|")
        for k, v in importance.items():
            L.append(f"| `{k}` | {v:.3f} |")
        L.append("")
        if "importance.png" in figs:
            L.append("![importance](figures/importance.png)")
            L.append("")
    else:
        L.append("Too few scored trials to judge.")
        L.append("")
    if o.mode == "pareto":
        L.append("## Pareto front")
        L.append("")
        front = sorted(study.best_trials, key=lambda t: t.values[0])
        L.append("| trial | mean IAE [m s] | mean effort [N² m² s] | " + " | ".join(p.key for p in space.params) + " |")
        L.append("|---|---|---|" + "---|" * len(space.params))
        for t in front:
            L.append(f"| {t.number} | {_fmt(t.values[0])} | {_fmt(t.values[1])} | "
                     + " | ".join(_fmt(t.user_attrs['gains'][p.key]) for p in space.params) + " |")
        L.append("")
        if "pareto.png" in figs:
            L.append("![pareto](figures/pareto.png)")
            L.append("")
    if "categories.png" in figs:
        L.append("![categories](figures/categories.png)")
        L.append("")
    path = os.path.join(out_dir, "report.md")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(L))
    rows = [{"number": t.number, "state": t.state.name, "params": t.params, "gains": t.user_attrs.get("gains"),
             "values": t.values, "score": t.user_attrs.get("score"), "fail_reason": t.user_attrs.get("fail_reason"),
             "start": t.user_attrs.get("start")} for t in all_trials]
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump({"best": None if best is None else best.number, "importance": importance, "trials": rows}, f,
                  indent=1, default=str)
    return path, best_path
