"""``python -m backstep``: compare controllers, sweep perturbations, run one scenario, list controllers.

    python -m backstep compare config/paper.yaml --out out/paper
    python -m backstep sweep config/sweeps/robustness.yaml --out out/sweep [--workers N] [--scheduler ADDRESS]
    python -m backstep run config/scenarios/circular.yaml --controller fixed --out out/circ [--figures]
    python -m backstep mujoco config/scenarios/circular.yaml --controller fixed --out out/mj [--model robot.xml]
    python -m backstep run config/scenarios/circular.yaml --mcap out/circular.mcap   # for Foxglove
    python -m backstep imperfections --out out/imperfections
    python -m backstep generalisation --out out/generalisation
    python -m backstep bag export out/circ --out out/circ.bag [--storage mcap]   # a ROS 2 bag (rosbags)
    python -m backstep bag import out/circ.bag --out out/circ_back
    python -m backstep tune config/scenarios/circular.yaml --space config/tune/fixed.yaml --trials 200 --out out/tune
    python -m backstep controllers

Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error (as the C++ CLI).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import List, Optional

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    from . import _core

    p = argparse.ArgumentParser(prog="python -m backstep",
                                description="Compare controllers, run one scenario, list controllers.",
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Controllers: " + ", ".join(_core.controller_types()))
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    c = sub.add_parser("compare", help="every scenario x controller x gain set of a config: report.md, figures",
                       description="Run every scenario x controller x gain set of CONFIG and write DIR/report.md, "
                                   "DIR/report.html (interactive, when plotly is installed), DIR/summary.json, "
                                   "DIR/summary_iae.png and DIR/<scenario>/<gain set>/fig*.png.")
    c.add_argument("config", metavar="CONFIG", help="comparison config, e.g. config/paper.yaml")
    c.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="scenario override for every run (repeatable), e.g. --set duration=5")
    c.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), metavar="N",
                   help="worker processes (default: %(default)s; 1 runs in this process)")
    c.add_argument("--no-figures", action="store_true", help="tables only")
    c.add_argument("--no-html", action="store_true", help="no report.html (the interactive report)")

    s = sub.add_parser("sweep", help="a robustness sweep on Dask: Parquet dataset, report.md",
                       description="Run every run of SWEEP.yaml (scenarios x controllers x perturbation categories) "
                                   "on a Dask cluster; write DIR/runs/part-*.parquet (one row per run), "
                                   "DIR/report.md, DIR/summary.json and DIR/figures/. The format of the sweep file: "
                                   "config/sweeps/README.md.")
    s.add_argument("sweep", metavar="SWEEP.yaml", help="sweep file, e.g. config/sweeps/robustness.yaml")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    s.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: one per core)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on an existing Dask cluster, e.g. tcp://host:8786 (default: $DASK_SCHEDULER_ADDRESS, "
                        "else a local cluster)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true",
                   help="complete the sweep already in DIR: compute only the runs it lacks (a fresh DIR starts)")
    g.add_argument("--restart", action="store_true", help="delete the results in DIR first")
    s.add_argument("--no-progress", action="store_true", help="no progress bar (a line every 10 %% instead)")
    from .sweep.spec import MAX_RUNS, PLAN_BYTES_PER_RUN

    s.add_argument("--max-runs", type=int, default=MAX_RUNS, metavar="N",
                   help=f"refuse a sweep of more runs, counted before anything is built (default: %(default)s; a "
                        f"planned run takes about {PLAN_BYTES_PER_RUN / 1000:.3g} kB of memory)")

    r = sub.add_parser("run", help="one scenario: log.csv, metrics.json (and figures, MCAP)",
                       description="Run one scenario file like `backstep run`, from Python: DIR/log.csv and "
                                   "DIR/metrics.json with --out, an MCAP file for Foxglove with --mcap.")
    r.add_argument("scenario", metavar="SCENARIO.yaml")
    r.add_argument("--controller", default=None, metavar="NAME",
                   help="controller (default: the scenario's controller.type)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key (repeatable)")
    r.add_argument("--out", metavar="DIR", help="write DIR/log.csv and DIR/metrics.json")
    r.add_argument("--figures", action="store_true", help="also write the seven figures into DIR")
    r.add_argument("--mcap", metavar="FILE.mcap",
                   help="write the run as MCAP (poses, path, commands, torques, gains) to replay in Foxglove")

    j = sub.add_parser("mujoco", help="one scenario against the MuJoCo physics engine (needs the [mujoco] extra)",
                       description="Run one scenario with MuJoCo in the plant's place: log.csv, metrics.json, figures.")
    _mujoco_arguments(j)
    im = sub.add_parser("imperfections", help="every controller under each imperfection of a real loop: report.md",
                        description="Every controller on the paper's scenarios and circular_mismatch under odometry, "
                                    "noise, delay (with and without compensation), actuator lag, a torque-speed "
                                    "limit and dropout: DIR/report.md and DIR/summary.json.")
    im.add_argument("--out", required=True, metavar="DIR")
    im.add_argument("--config-dir", default="config", metavar="DIR", help="where scenarios/ is (default: config)")

    ge = sub.add_parser("generalisation", help="the adaptive controllers beyond the paper's four paths: report.md",
                        description="fixed, adaptive-exact and adaptive-nn on every config/benchmark/ scenario and "
                                    "the paper's four, from the paper's and from detuned gains: the IAE cut per "
                                    "family, design and held-out sets: DIR/report.md and DIR/summary.json.")
    ge.add_argument("--out", required=True, metavar="DIR")
    ge.add_argument("--config-dir", default="config", metavar="DIR",
                    help="where benchmark/ and scenarios/ are (default: config)")

    b = sub.add_parser("bag", help="a run as a ROS 2 bag and back (needs the [bags] extra: rosbags)",
                       description="export: a run directory (log.csv, metrics.json) as a rosbag2 (/odom, /cmd_vel, "
                                   "/joint_states, /tf, /plan, /reference/twist); import: such a bag as a run "
                                   "directory. The topics: docs/guide/robots.md.")
    bsub = b.add_subparsers(dest="bag_command", metavar="export|import", required=True)
    be = bsub.add_parser("export", help="a run directory as a bag")
    be.add_argument("run", metavar="RUN_DIR")
    be.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3")
    bi = bsub.add_parser("import", help="a bag as a run directory (log.csv, metrics.json)")
    bi.add_argument("bag", metavar="BAG")
    for q in (be, bi):
        q.add_argument("--out", required=True, metavar="BAG" if q is be else "DIR")
        q.add_argument("--scenario", default=None, metavar="SCENARIO.yaml",
                       help="the run's scenario (export: wheel radius and track; import: period, gains)")
        q.add_argument("--topic", action="append", default=[], metavar="KEY=NAME",
                       help="another name for a topic (repeatable), e.g. odom=/robot/odom")

    tu = sub.add_parser("tune", help="tune a controller's parameters offline: Optuna on perturbed runs, on Dask",
                        description="Optuna (TPE or CMA-ES) over the parameters SPACE.yaml names, each trial scored "
                                    "on the sweep's perturbed runs; the study in DIR (resumable), DIR/best.yaml, "
                                    "DIR/report.md, DIR/figures/. The format: docs/guide/tuning.md.")
    from .tune.cli import add_arguments as _tune_arguments

    _tune_arguments(tu)

    sub.add_parser("controllers", help="list the controller names")
    return p


def _mujoco_arguments(p: argparse.ArgumentParser) -> None:
    from importlib import import_module

    try:  # backstep.mujoco.cli without importing MuJoCo (the --help of a plain install still works)
        import_module(".mujoco.cli", __package__).add_arguments(p)
    except ImportError:
        p.add_argument("args", nargs="*")


def _mujoco(args: argparse.Namespace) -> int:
    from .mujoco.cli import run  # ImportError with the install hint when MuJoCo is missing

    return run(args)


def _compare(args: argparse.Namespace) -> int:
    from .compare import load_comparison, run_comparison

    cfg = load_comparison(args.config, args.set)
    n = len(cfg.scenarios) * len(cfg.controllers) * len(cfg.gain_sets)
    print(f"compare: {len(cfg.scenarios)} scenarios x {len(cfg.controllers)} controllers "
          f"({', '.join(cfg.controllers)}) x {len(cfg.gain_sets)} gain sets = {n} runs -> {args.out}", flush=True)
    t0 = time.perf_counter()
    html = False if args.no_html else None  # None: when plotly is installed
    run_comparison(cfg, args.out, jobs=max(1, args.jobs), figures=not args.no_figures,
                   echo=lambda s: print(s, flush=True), html=html)
    print(f"compare: done in {time.perf_counter() - t0:.1f} s")
    print(f"  report:  {os.path.join(args.out, 'report.md')}")
    if os.path.isfile(os.path.join(args.out, "report.html")) and not args.no_html:
        print(f"  interactive: {os.path.join(args.out, 'report.html')}")
    print(f"  metrics: {os.path.join(args.out, 'summary.json')}")
    if not args.no_figures:
        print(f"  figures: {os.path.join(args.out, '<scenario>', '<gain set>', 'fig*.png')}, "
              f"{os.path.join(args.out, 'summary_iae.png')}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    try:
        from .sweep import run_sweep
    except ImportError as e:
        raise RuntimeError(f"the sweep needs dask[distributed], pyarrow and tqdm ({e}); `make sweep-deps` "
                           f"installs them into .venv") from None
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers}: expected at least 1")
    if args.workers is not None and args.scheduler:
        raise ValueError("--workers starts a local cluster; with --scheduler the cluster's workers run the sweep")
    if args.max_runs < 1:
        raise ValueError(f"--max-runs {args.max_runs}: expected at least 1")
    try:
        run_sweep(args.sweep, args.out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                  restart=args.restart, progress=False if args.no_progress else None,
                  echo=lambda s: print(s, flush=True), max_runs=args.max_runs)
    except KeyboardInterrupt:
        return 130
    except (MemoryError, RecursionError) as e:  # one line, not a traceback (reading and planning name the file)
        what = "memory" if isinstance(e, MemoryError) else "stack"
        print(f"backstep: error: {args.sweep}: the sweep ran out of {what} ({type(e).__name__})", file=sys.stderr)
        return 1
    return 0


def _run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from .simulate import load_scenario, simulate

    if not args.out and not args.mcap:
        parser.error("run: give --out DIR, --mcap FILE.mcap or both")
    if args.figures and not args.out:
        parser.error("run: --figures needs --out DIR")
    r = simulate(load_scenario(args.scenario, args.set, overrides_name="--set"), args.controller)
    written = []
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        r.write_log_csv(os.path.join(args.out, "log.csv"))
        r.write_metrics_json(os.path.join(args.out, "metrics.json"))
        if args.figures:
            from .figures import save_all

            save_all([r], args.out)
        written.append(args.out)
    if args.mcap:
        r.to_mcap(args.mcap)
        written.append(args.mcap)
    m = r.metrics
    reach = m.get("reach_time_s")
    print(f"{r.scenario} ({r.controller}): position IAE {m['position_iae_m_s']:.4g} m s, steady-state RMS "
          f"{m['position_steady_state_rms_m']:.4g} m, reach time {'never' if reach is None else f'{reach:.4g} s'}, "
          f"max |tau| {m['torque_max_n_m']:.4g} N m -> {', '.join(written)}")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    """``python -m backstep``: the CLI's commands from Python (argv defaults to sys.argv[1:]); returns the exit code."""
    from . import _core

    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "compare":
            return _compare(args)
        if args.command == "run":
            return _run(args, parser)
        if args.command == "mujoco":
            return _mujoco(args)
        if args.command == "imperfections":
            from .imperfections import main as imperfections

            return imperfections(args.out, args.config_dir)
        if args.command == "generalisation":
            from .generalisation import main as generalisation

            return generalisation(args.out, args.config_dir)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "bag":
            from .bag import main as bag

            return bag(args)
        if args.command == "tune":
            from .tune.cli import run as tune

            return tune(args)
        if args.command == "controllers":
            print("\n".join(_core.controller_types()))
            return 0
        parser.print_help()
        return 2
    except (_core.ConfigError, ValueError, OSError, ImportError) as e:
        print(f"backstep: error: {e}", file=sys.stderr)
        return 2
    except (RuntimeError, ImportError) as e:  # ImportError: an optional package (mcap, plotly) is missing
        print(f"backstep: error: {e}", file=sys.stderr)
        return 1
