"""Every scenario x controller x gain set: figures, report.md, report.html, summary.json.

    python -m backstep compare config/paper.yaml --out out/paper

The config (YAML) names the scenario files (relative to the config), the
controllers (``all``: every one of ``backstep.controller_types()``) and the
gain sets (overrides applied to each scenario, like the CLI's ``--set``)::

    scenarios: [scenarios/linear.yaml, scenarios/circular.yaml]
    extra_scenarios: [scenarios/circular_mismatch.yaml]   # optional, reported apart
    controllers: all                 # backstep.controller_types(): the C++ ones and nmpc
    gain_sets:
      paper: {}
      detuned: {controller.gains.k_y: 5, controller.gains.k_theta: 2, controller.gains.k_x: 1}
    overrides: {}                                         # optional, applied to every run

Each run is ~10 ms of C++; the figures are what takes time, so the work is
split by (scenario, gain set) over a small process pool.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import re
import time
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Dict, List, NoReturn, Optional, Sequence, Tuple

from . import _core
from ._yaml import override_strings

__all__ = ["ComparisonConfig", "load_comparison", "run_comparison", "Job", "JobResult"]


@dataclass
class Scenario:
    path: str  # absolute
    display: str  # as written in the config
    extra: bool = False


@dataclass
class ComparisonConfig:
    """A comparison file (config/paper.yaml) as loaded: its scenarios, controllers and gain sets."""

    path: str
    title: str
    scenarios: List[Scenario]
    controllers: List[str]
    gain_sets: Dict[str, List[str]]  # name -> override strings
    overrides: List[str] = field(default_factory=list)  # applied to every run, before the gain set's
    mujoco: bool = False  # also every run on MuJoCo (backstep.mujoco), when it is installed
    motions: List[str] = field(default_factory=list)  # scenario files of the motions section (absolute)
    benchmark: Optional[str] = None  # directory of benchmark paths (absolute), for the generalisation section
    benchmark_display: str = ""  # as the config names it


def _fail(path: str, message: str) -> NoReturn:
    e = _core.ConfigError(f"{path}: {message}")
    e.file, e.line, e.key, e.detail = path, 0, "", message
    raise e


def load_comparison(path: str, extra_overrides: Sequence[str] = ()) -> ComparisonConfig:
    """Read and check a comparison config. Raises backstep.ConfigError."""
    import yaml

    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as e:
        _fail(path, f"cannot read comparison config: {e.strerror}")
    except yaml.YAMLError as e:
        _fail(path, f"not valid YAML: {str(e).splitlines()[0]}")
    if not isinstance(data, Mapping):
        _fail(path, "expected a map with scenarios:, controllers: and gain_sets:")
    known = {"title", "scenarios", "extra_scenarios", "controllers", "gain_sets", "overrides", "mujoco", "motions",
             "benchmark"}
    unknown = sorted(set(data) - known)
    if unknown:
        _fail(path, f"unknown key {unknown[0]!r}; expected one of {', '.join(sorted(known))}")
    base = os.path.dirname(os.path.abspath(path))

    scenarios: List[Scenario] = []
    for key, extra in (("scenarios", False), ("extra_scenarios", True)):
        items = data.get(key) or []
        if not isinstance(items, list) or not all(isinstance(s, str) for s in items):
            _fail(path, f"{key}: expected a list of scenario file paths (relative to the config)")
        for s in items:
            full = os.path.normpath(os.path.join(base, s))
            if not os.path.isfile(full):
                _fail(path, f"{key}: {s}: no such file (looked for {full})")
            scenarios.append(Scenario(full, s, extra))
    if not scenarios:
        _fail(path, "scenarios: at least one scenario file is needed")
    motions = data.get("motions") or []
    if not isinstance(motions, list) or not all(isinstance(s, str) for s in motions):
        _fail(path, "motions: expected a list of scenario file paths (relative to the config)")
    motion_paths: List[str] = []
    for s in motions:
        full = os.path.normpath(os.path.join(base, s))
        if not os.path.isfile(full):
            _fail(path, f"motions: {s}: no such file (looked for {full})")
        motion_paths.append(full)
    benchmark = data.get("benchmark")
    benchmark_dir: Optional[str] = None
    if benchmark is not None:
        if not isinstance(benchmark, str):
            _fail(path, "benchmark: expected a directory of benchmark scenario files (relative to the config)")
        benchmark_dir = os.path.normpath(os.path.join(base, benchmark))
        if not os.path.isdir(benchmark_dir):
            _fail(path, f"benchmark: {benchmark}: no such directory (looked for {benchmark_dir})")
        from .generalisation import benchmark_files

        try:
            if not benchmark_files(benchmark_dir):
                _fail(path, f"benchmark: {benchmark}: no .yaml scenario files in {benchmark_dir}")
        except ValueError as e:
            _fail(path, f"benchmark: {e}")

    from . import controller_types

    types = controller_types()
    ctrl = data.get("controllers", "all")
    if ctrl in (None, "all"):
        controllers = types
    elif isinstance(ctrl, list) and ctrl and all(isinstance(c, str) for c in ctrl):
        for c in ctrl:
            if c not in types:
                _fail(path, f"controllers: {c!r} is not a controller; expected 'all' or some of {', '.join(types)}")
        controllers = list(dict.fromkeys(ctrl))
    else:
        _fail(path, f"controllers: expected 'all' or a list of {', '.join(types)}")

    gs = data.get("gain_sets") or {"paper": {}}
    if not isinstance(gs, Mapping):
        _fail(path, "gain_sets: expected a map name -> overrides (e.g. paper: {})")
    gain_sets: Dict[str, List[str]] = {}
    for name, ov in gs.items():
        if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9_.-]+$", name):
            _fail(path, f"gain_sets: {name!r}: names are letters, digits, _ . -")
        try:
            gain_sets[name] = override_strings(ov or {})
        except TypeError as e:
            _fail(path, f"gain_sets.{name}: {e}")
    try:
        overrides = override_strings(data.get("overrides") or {}) + list(extra_overrides)
    except TypeError as e:
        _fail(path, f"overrides: {e}")
    title = data.get("title") or "Controller comparison"
    if not isinstance(data.get("mujoco", False), bool):
        _fail(path, "mujoco: expected true or false")
    return ComparisonConfig(os.path.abspath(path), str(title), scenarios, controllers, gain_sets, overrides,
                            data.get("mujoco", False), motion_paths, benchmark_dir, benchmark or "")


@dataclass
class Job:
    """One scenario x one gain set: all controllers, their figures."""

    scenario_path: str
    gain_set: str
    overrides: List[str]
    controllers: List[str]
    out_dir: str  # DIR/<scenario>/<gain set>
    rel_dir: str
    figures: bool = True
    interactive: bool = False  # also the plotly figures of report.html
    overrides_name: str = "overrides"  # where an error in the overrides says they came from


@dataclass
class JobResult:
    """What one job (a scenario with one gain set, every controller) produced: the runs' metrics and files."""

    scenario: str
    gain_set: str
    rel_dir: str
    runs: List[Dict[str, Any]]
    settings: Dict[str, Any]
    figures: Dict[str, str]
    seconds: float
    interactive: List[Tuple[str, str, str]] = field(default_factory=list)  # (stem, label, plotly JSON)


def _vec(v: Any) -> List[float]:
    return [float(x) for x in list(v)]


def scenario_settings(cfg: _core.ScenarioConfig) -> Dict[str, Any]:
    """The settings a report states, read from the ScenarioConfig (no computation)."""
    b = cfg.controller.backstepping
    robot = cfg.robot
    robot_fields = ["chassis_mass", "chassis_inertia", "wheel_mass", "wheel_spin_inertia", "wheel_diameter_inertia",
                    "wheel_radius", "half_track", "com_offset", "com_height", "caster_offset",
                    "friction_coefficient"]
    s: Dict[str, Any] = {
        "name": cfg.name,
        "duration_s": cfg.duration,
        "control_period_s": cfg.control_period,
        "substeps": cfg.substeps,
        "initial_pose": _vec(cfg.initial_pose),
        "trajectory": str(cfg.trajectory.type).split(".")[-1],
        "robot": {k: getattr(robot, k) for k in robot_fields},
        "plant_robot": {k: getattr(cfg.plant.robot, k) for k in robot_fields},
        "plant_friction_viscous": cfg.plant.friction.viscous,
        "plant_disturbance": {"bias": _vec(cfg.plant.disturbance.bias),
                              "amplitude": _vec(cfg.plant.disturbance.amplitude),
                              "frequency": cfg.plant.disturbance.frequency},
        "gains": {"k_x": b.gains.k_x, "k_y": b.gains.k_y, "k_theta": b.gains.k_theta},
        "limits": {"v_max": b.limits.v_max, "omega_max": b.limits.omega_max, "accel_max": b.limits.accel_max,
                   "alpha_max": b.limits.alpha_max},
        "wheel_pd": {"kp": _vec(b.wheel_pd.kp), "kd": _vec(b.wheel_pd.kd),
                     "derivative_filter": b.wheel_pd.derivative_filter, "torque_max": b.wheel_pd.torque_max,
                     "curvature_keeping": bool(b.wheel_pd.curvature_keeping)},
    }
    adaptive = getattr(cfg.controller, "adaptive", None)
    if adaptive is not None:
        a: Dict[str, Any] = {}
        for k in ("cost_weights", "learning_rate", "adapt", "k_min", "k_max", "gradient", "gradient_scale",
                  "leakage", "min_damping"):
            if hasattr(adaptive, k):
                v = getattr(adaptive, k)
                if hasattr(v, "tolist"):
                    v = v.tolist()
                elif not isinstance(v, (int, float, str, bool)):
                    v = str(v).split(".")[-1]
                a[k] = v
        nn_rate = getattr(cfg.controller, "nn_learning_rate", None)
        if nn_rate is not None:
            a["nn_learning_rate"] = [float(x) for x in nn_rate]
        s["adaptive"] = a
    return s


def _json_number(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _gain_summary(log: Mapping) -> Dict[str, Dict[str, float]]:
    """Initial, final, min and max of each gain column, and its spread over the
    last 20 % of the run (read off the log)."""
    out = {}
    for k in ("k_x", "k_y", "k_theta"):
        col = log[k]
        if len(col) == 0:
            continue
        late = col[int(0.8 * len(col)):]
        out[k] = {"initial": float(col[0]), "final": float(col[-1]), "min": float(col.min()),
                  "max": float(col.max()), "late_spread": float(late.max() - late.min())}
    return out


#: The controllers without back-stepping gains (their log's gain columns are zero).
_NO_GAINS = ("pure-pursuit", "nmpc")


def run_job(job: Job) -> JobResult:
    """Run one scenario x gain set for every controller; write its figures."""
    from .simulate import load_scenario, simulate

    t0 = time.perf_counter()
    cfg = load_scenario(job.scenario_path, job.overrides, overrides_name=job.overrides_name)
    results = [simulate(cfg, c) for c in job.controllers]
    runs = []
    for r in results:
        runs.append({
            "controller": r.controller,
            "metrics": r.metrics,
            "faults": r.faults,
            "rows": r.log.rows,
            "gains": _gain_summary(r.log) if r.controller not in _NO_GAINS else {},
            **({"solver": r.solver} if r.solver is not None else {}),
        })
    figures: Dict[str, str] = {}
    if job.figures:
        from .figures import save_all

        written = save_all(results, job.out_dir, subtitle=f"gain set {job.gain_set}", order=job.controllers)
        figures = {stem: os.path.join(job.rel_dir, os.path.basename(p)) for stem, p in written.items()}
    interactive: List[Tuple[str, str, str]] = []
    if job.figures and job.interactive:
        from .figures_interactive import job_figures

        interactive = job_figures(results, subtitle=f"gain set {job.gain_set}", order=job.controllers)
    return JobResult(cfg.name, job.gain_set, job.rel_dir, runs, scenario_settings(cfg), figures,
                     time.perf_counter() - t0, interactive)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "scenario"


def html_available() -> Optional[str]:
    """None if report.html can be written here, else what to install."""
    try:
        import markdown_it  # noqa: F401
        import plotly  # noqa: F401
        import shapely  # noqa: F401
    except ImportError as e:
        return f"{e.name} is not installed (pip install 'backstep[report]')"
    return None


def run_comparison(config: ComparisonConfig, out_dir: str, jobs: int = 2, figures: bool = True,
                   echo: Any = print, html: Optional[bool] = None) -> Dict[str, Any]:
    """Run everything, write DIR/report.md, DIR/summary.json and the figures; returns the summary.

    html: also DIR/report.html (interactive figures with ``figures``); None: when plotly,
    markdown-it-py and shapely are installed (else a line says what is missing).
    """
    from .report import write_report

    if html is None:
        missing = html_available()
        html = missing is None
        if missing:
            echo(f"  report.html skipped: {missing}")
    t0 = time.perf_counter()
    os.makedirs(out_dir, exist_ok=True)
    work: List[Job] = []
    names: Dict[str, str] = {}
    shown = os.path.relpath(config.path) if not os.path.relpath(config.path).startswith("..") else config.path
    for sc in config.scenarios:
        # The scenario's name (for folder names) from its file, with the shared overrides
        # (an error in one is theirs; the jobs' can then only be their gain set's).
        name = load_scenario_name(sc.path, config.overrides, f"{shown}: overrides or --set")
        if name in names.values():
            name = f"{name}_{len(names)}"
        names[sc.path] = name
        for gs, ov in config.gain_sets.items():
            rel = os.path.join(_safe(name), _safe(gs))
            work.append(Job(sc.path, gs, config.overrides + ov, config.controllers, os.path.join(out_dir, rel), rel,
                            figures, html, f"{shown}: gain_sets.{gs}"))
    results: List[JobResult] = []
    if jobs > 1 and len(work) > 1:
        # spawn: no fork of a process that may hold threads (matplotlib, numpy).
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=ctx) as pool:
            for res in pool.map(run_job, work):
                results.append(res)
                echo(f"  {res.scenario:<18} {res.gain_set:<10} {len(res.runs)} controllers  {res.seconds:5.1f} s")
    else:
        for job in work:
            res = run_job(job)
            results.append(res)
            echo(f"  {res.scenario:<18} {res.gain_set:<10} {len(res.runs)} controllers  {res.seconds:5.1f} s")

    extra = {names[sc.path] for sc in config.scenarios if sc.extra}
    summary = {
        "title": config.title,
        "config": config.path,
        "controllers": config.controllers,
        "gain_sets": config.gain_sets,
        "overrides": config.overrides,
        "scenarios": [{"name": names[sc.path], "file": sc.display, "extra": sc.extra} for sc in config.scenarios],
        "runs": [],
        "settings": {},
    }
    for res in results:
        summary["settings"].setdefault(res.scenario, {})[res.gain_set] = res.settings
        for run in res.runs:
            summary["runs"].append({"scenario": res.scenario, "gain_set": res.gain_set, "extra": res.scenario in extra,
                                    "figures": res.figures, **run})
    if figures:
        from .figures import DPI, summary_bar_figure

        fig = summary_bar_figure(_iae_values(summary), config.controllers)
        fig.savefig(os.path.join(out_dir, "summary_iae.png"), dpi=DPI)
        summary["summary_figure"] = "summary_iae.png"
    if config.motions:
        from .report_motions import motion_runs

        summary["motions"] = motion_runs(config.motions, config.controllers, config.overrides, out_dir, figures, echo)
    if config.benchmark:
        summary["benchmark"] = _benchmark_runs(config, out_dir if figures else None, echo)
    if config.mujoco:
        summary["mujoco"] = _engine_runs(config, out_dir, jobs, echo)
    summary["seconds"] = time.perf_counter() - t0
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(_clean(summary), f, indent=2, allow_nan=False)
        f.write("\n")
    write_report(summary, os.path.join(out_dir, "report.md"))
    if html:
        write_report_html(summary, results, os.path.join(out_dir, "report.html"))
    return summary


def _benchmark_runs(config: ComparisonConfig, figure_dir: Optional[str], echo: Any) -> Dict[str, Any]:
    """The generalisation study (backstep.generalisation) on the benchmark directory's paths and the
    comparison's own scenarios (family 'paper'), with the comparison's overrides; and the learnt
    sensitivity against the plant's, its figure into figure_dir/sensitivity.png."""
    from .generalisation import benchmark_files, run_study, sensitivity_study

    scenarios = benchmark_files(config.benchmark or "")
    scenarios += [{"path": sc.path, "name": os.path.splitext(os.path.basename(sc.path))[0], "family": "paper",
                   "held_out": False} for sc in config.scenarios if not sc.extra]
    t0 = time.perf_counter()
    rows = run_study(scenarios=scenarios, base_overrides=config.overrides)
    sensitivity = sensitivity_study(config.benchmark or "", figure_dir, config.overrides)
    if echo:
        echo(f"compare: benchmark paths: {len(rows)} runs in {time.perf_counter() - t0:.1f} s")
    return {"dir": config.benchmark_display, "rows": rows, "sensitivity": sensitivity}


def _engine_runs(config: ComparisonConfig, out_dir: str, jobs: int, echo: Any) -> Optional[Dict[str, Any]]:
    """The same runs on MuJoCo (backstep/mujoco/report.py), or None when it is not installed."""
    import importlib.util

    if importlib.util.find_spec("mujoco") is None:
        echo("  mujoco: not installed (pip install '.[mujoco]'), its section is left out")
        return None
    from .mujoco.report import demo_section

    return demo_section(config, out_dir, jobs, echo)


def _iae_values(summary: Dict[str, Any]) -> Dict[str, Dict[str, Dict[str, Optional[float]]]]:
    """values[gain set][scenario][controller] = position IAE, as the summary charts show it."""
    values: Dict[str, Dict[str, Dict[str, Optional[float]]]] = {}
    for run in summary["runs"]:
        values.setdefault(run["gain_set"], {}).setdefault(run["scenario"], {})[run["controller"]] = \
            run["metrics"].get("position_iae_m_s")
    return values


def write_report_html(summary: Dict[str, Any], results: Sequence[JobResult], path: str) -> None:
    """report.html: report.md's text with its charts and each scenario's figures interactive."""
    from .figures_interactive import summary_bar, to_json
    from .report import render_report
    from .report_html import Plots, write_html

    plots: Plots = {}
    if summary.get("summary_figure"):
        fig = summary_bar(_iae_values(summary), summary["controllers"])
        plots[summary["summary_figure"]] = [("summary_iae", "position IAE", to_json(fig))]
    for res in results:
        if res.interactive and "fig1_path" in res.figures:
            plots[res.figures["fig1_path"]] = res.interactive
    write_html(render_report(summary), plots, summary["controllers"], path)


def load_scenario_name(path: str, overrides: Sequence[str], overrides_name: str = "overrides") -> str:
    from .simulate import load_scenario

    return load_scenario(path, list(overrides), overrides_name=overrides_name).name


def _clean(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return _json_number(v)
