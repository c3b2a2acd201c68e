"""``python -m backstep``: compare controllers, run one scenario, list controllers.

    python -m backstep compare config/paper.yaml --out out/paper
    python -m backstep run config/scenarios/circular.yaml --controller fixed --out out/circ [--figures]
    python -m backstep imperfections --out out/imperfections
    python -m backstep generalisation --out out/generalisation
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
                                   "DIR/summary.json, DIR/summary_iae.png and DIR/<scenario>/<gain set>/fig*.png.")
    c.add_argument("config", metavar="CONFIG", help="comparison config, e.g. config/paper.yaml")
    c.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="scenario override for every run (repeatable), e.g. --set duration=5")
    c.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), metavar="N",
                   help="worker processes (default: %(default)s; 1 runs in this process)")
    c.add_argument("--no-figures", action="store_true", help="tables only")

    r = sub.add_parser("run", help="one scenario: log.csv, metrics.json (and figures)",
                       description="Run one scenario file like `backstep run`, from Python.")
    r.add_argument("scenario", metavar="SCENARIO.yaml")
    r.add_argument("--controller", default=None, metavar="NAME",
                   help="controller (default: the scenario's controller.type)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key (repeatable)")
    r.add_argument("--out", required=True, metavar="DIR")
    r.add_argument("--figures", action="store_true", help="also write the seven figures")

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

    sub.add_parser("controllers", help="list the controller names")
    return p


def _compare(args: argparse.Namespace) -> int:
    from .compare import load_comparison, run_comparison

    cfg = load_comparison(args.config, args.set)
    n = len(cfg.scenarios) * len(cfg.controllers) * len(cfg.gain_sets)
    print(f"compare: {len(cfg.scenarios)} scenarios x {len(cfg.controllers)} controllers "
          f"({', '.join(cfg.controllers)}) x {len(cfg.gain_sets)} gain sets = {n} runs -> {args.out}", flush=True)
    t0 = time.perf_counter()
    run_comparison(cfg, args.out, jobs=max(1, args.jobs), figures=not args.no_figures,
                   echo=lambda s: print(s, flush=True))
    print(f"compare: done in {time.perf_counter() - t0:.1f} s")
    print(f"  report:  {os.path.join(args.out, 'report.md')}")
    print(f"  metrics: {os.path.join(args.out, 'summary.json')}")
    if not args.no_figures:
        print(f"  figures: {os.path.join(args.out, '<scenario>', '<gain set>', 'fig*.png')}, "
              f"{os.path.join(args.out, 'summary_iae.png')}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from .simulate import simulate

    r = simulate(args.scenario, args.controller, args.set)
    os.makedirs(args.out, exist_ok=True)
    r.write_log_csv(os.path.join(args.out, "log.csv"))
    r.write_metrics_json(os.path.join(args.out, "metrics.json"))
    if args.figures:
        from .figures import save_all

        save_all([r], args.out)
    m = r.metrics
    reach = m.get("reach_time_s")
    print(f"{r.scenario} ({r.controller}): position IAE {m['position_iae_m_s']:.4g} m s, steady-state RMS "
          f"{m['position_steady_state_rms_m']:.4g} m, reach time {'never' if reach is None else f'{reach:.4g} s'}, "
          f"max |tau| {m['torque_max_n_m']:.4g} N m -> {args.out}")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    from . import _core

    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "compare":
            return _compare(args)
        if args.command == "run":
            return _run(args)
        if args.command == "imperfections":
            from .imperfections import main as imperfections

            return imperfections(args.out, args.config_dir)
        if args.command == "generalisation":
            from .generalisation import main as generalisation

            return generalisation(args.out, args.config_dir)
        if args.command == "controllers":
            print("\n".join(_core.controller_types()))
            return 0
        parser.print_help()
        return 2
    except (_core.ConfigError, ValueError, OSError) as e:
        print(f"backstep: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"backstep: error: {e}", file=sys.stderr)
        return 1
