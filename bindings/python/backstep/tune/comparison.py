"""The comparison the paper did not make: an offline tune against online adaptation, on the right robot and
on the wrong one (``make tune-study``; docs/results/tuning.md).

    python -m backstep.tune.comparison --out out/tune-study [--trials 200] [--workers N]

1. Tunes the fixed-gain controller (config/tune/benchmark.yaml: K_x, K_y, K_theta, K_P) for 200 trials on
   the design set of config/benchmark/ (``# held_out: false``) for the nominal robot, and again for each
   perturbed robot (chassis and wheel mass x2, viscous wheel friction 0.3 N m s/rad, 10 ms of measurement
   delay: config/tune/benchmark-delay.yaml, whose K_P range the delay's wheel-loop margin caps).
2. Judges, on the held-out set (and the design set), on every robot: fixed with the paper's, the detuned
   and the tuned gains (tuned for the nominal robot and for that robot); adaptive-exact and adaptive-nn
   started from the detuned, the paper's and the nominal-tuned gains. One simulate_batch call per
   scenario and controller; the success criterion is the robustness sweep's.
Writes DIR/report.md (the table), DIR/summary.json, and each tune's study in DIR/tune-<robot>/.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

__all__ = ["ROBOTS", "main", "run_comparison"]

ROBOTS = {"nominal": {}, "mass x2": {"plant.mass_scale": 2.0}, "friction": {"plant.friction.viscous": 0.3},
          "delay 10 ms": {"sensors.delay": 0.01}}
PAPER = {"controller.gains.k_x": 1.0, "controller.gains.k_y": 55.0, "controller.gains.k_theta": 15.0}
DETUNED = {"controller.gains.k_x": 1.0, "controller.gains.k_y": 5.0, "controller.gains.k_theta": 2.0}


def _slug(name: str) -> str:
    return name.replace(" ", "-").replace("x2", "2x")


def _judge(paths: Sequence[str], controller: str, overrides: Dict[str, Any]) -> Dict[str, Any]:
    """Every path once with `overrides`: mean position IAE and the sweep criterion's success rate."""
    from ..sweep import kernel
    from ..sweep.outcome import judge
    from ..sweep.spec import load_sweep

    crit = load_sweep(_sweep()).criterion
    iae, ok, sat = [], [], []
    for p in paths:
        m, errors, _ = kernel.simulate_runs(p, controller, [overrides])
        if errors[0] is not None:
            raise RuntimeError(f"{p}, {controller}: {errors[0]}")
        iae.append(float(m["position_iae_m_s"][0]))
        sat.append(float(m["saturated_fraction"][0]))
        ok.append(bool(judge(crit, m, errors)["success"][0]))
    return {"iae": float(np.mean(iae)), "success": float(np.mean(ok)), "saturation": float(np.mean(sat)),
            "per_path": iae}


def _root() -> str:
    return os.environ.get("BACKSTEP_ROOT", os.getcwd())


def _sweep() -> str:
    return os.path.join(_root(), "config", "sweeps", "robustness.yaml")


def run_comparison(out_dir: str, trials: int = 200, workers: Optional[int] = None,
                   echo=print) -> Dict[str, Any]:
    from distributed import Client

    from ..generalisation import benchmark_files
    from ..sweep.engine import local_cluster
    from .report import load_fragment
    from .study import run_tune

    root = _root()
    files = benchmark_files(os.path.join(root, "config", "benchmark"))
    design = [f["path"] for f in files if not f["held_out"]]
    held = [f["path"] for f in files if f["held_out"]]
    os.makedirs(out_dir, exist_ok=True)
    tuned: Dict[str, Dict[str, float]] = {}
    seconds: Dict[str, float] = {}
    with local_cluster(workers, dashboard=None) as cluster, Client(cluster) as client:
        for robot, ov in ROBOTS.items():
            space = "benchmark-delay.yaml" if "sensors.delay" in ov else "benchmark.yaml"
            d = os.path.join(out_dir, f"tune-{_slug(robot)}")
            t0 = time.perf_counter()
            r = run_tune(design, os.path.join(root, "config", "tune", space), d, trials=trials, client=client,
                         overrides=ov, resume=True, echo=lambda s: None)
            seconds[robot] = time.perf_counter() - t0
            tuned[robot] = load_fragment(r.best)
            echo(f"tune-study: tuned for {robot} in {seconds[robot]:.1f} s: "
                 + ", ".join(f"{k.split('.')[-1]} {v:.4g}" for k, v in tuned[robot].items()))
    rows: List[Dict[str, Any]] = []
    for robot, ov in ROBOTS.items():
        configs = [("fixed", "paper", "fixed", PAPER), ("fixed", "detuned", "fixed", DETUNED),
                   ("fixed", "tuned for nominal", "fixed", tuned["nominal"])]
        if robot != "nominal":
            configs.append(("fixed", f"tuned for {robot}", "fixed", tuned[robot]))
        for ctrl in ("adaptive-exact", "adaptive-nn"):
            configs += [(ctrl, "detuned", ctrl, DETUNED), (ctrl, "paper", ctrl, PAPER),
                        (ctrl, "tuned for nominal", ctrl, tuned["nominal"])]
        for label, start, ctrl, gains in configs:
            row = {"robot": robot, "controller": label, "start": start}
            for name, paths in (("held_out", held), ("design", design)):
                row[name] = _judge(paths, ctrl, {**ov, **gains})
            rows.append(row)
            echo(f"tune-study: {robot:12s} {label:15s} from {start:22s} held-out IAE {row['held_out']['iae']:.4g}, "
                 f"success {row['held_out']['success']:.0%}")
    summary = {"tuned": tuned, "tune_seconds": seconds, "trials": trials, "rows": rows,
               "design": [os.path.basename(p) for p in design], "held_out": [os.path.basename(p) for p in held]}
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=1)
    with open(os.path.join(out_dir, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(table(summary)) + "\n")
    return summary


def table(summary: Dict[str, Any]) -> List[str]:
    L = [f"# Offline tune against online adaptation ({summary['trials']} trials a tune)", "",
         "Mean position IAE [m s] over the held-out paths (" + ", ".join(summary["held_out"]) + "), their "
         "success rate (the robustness sweep's criterion), and the design set's IAE (" +
         ", ".join(summary["design"]) + ").", "",
         "| robot | controller | started from | held-out IAE | held-out success | design IAE |",
         "|---|---|---|---|---|---|"]
    for r in summary["rows"]:
        L.append(f"| {r['robot']} | {r['controller']} | {r['start']} | {r['held_out']['iae']:.3f} | "
                 f"{100 * r['held_out']['success']:.0f} % | {r['design']['iae']:.3f} |")
    L.append("")
    L.append("Tuned gains: " + "; ".join(f"{robot}: " + ", ".join(f"{k.split('.')[-1]} {v:.4g}"
                                                                 for k, v in g.items())
                                         for robot, g in summary["tuned"].items()))
    L.append("")
    L.append("Wall time of each tune: " + ", ".join(f"{robot} {s:.1f} s" for robot, s in
                                                    summary["tune_seconds"].items()))
    return L


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m backstep.tune.comparison", description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--trials", type=int, default=200)
    p.add_argument("--workers", type=int, default=None)
    a = p.parse_args(argv)
    t0 = time.perf_counter()
    run_comparison(a.out, a.trials, a.workers, echo=lambda s: print(s, flush=True))
    print(f"tune-study: done in {time.perf_counter() - t0:.1f} s -> {os.path.join(a.out, 'report.md')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
