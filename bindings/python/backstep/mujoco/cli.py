"""``python -m backstep mujoco SCENARIO.yaml --controller C [--model robot.xml] --out DIR``.

Writes DIR/log.csv (the core's columns, then slip_r, slip_l, pitch, roll,
normal_r, normal_l, normal_other), DIR/metrics.json (as `backstep run`),
DIR/fig_overlay.png (MuJoCo beside the planar plant of the same scenario),
DIR/fig_engine.png (slip, pitch and roll, normal forces) and, with
--figures, the paper's seven figures of the engine run.
"""

from __future__ import annotations

import argparse
import os
import sys

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    from .model import BASE_BODY, LEFT_WHEEL, RIGHT_WHEEL

    p.add_argument("scenario", metavar="SCENARIO.yaml")
    p.add_argument("--controller", default=None, metavar="NAME",
                   help="controller (default: the scenario's controller.type)")
    p.add_argument("--model", default=None, metavar="ROBOT.xml",
                   help="an MJCF of your robot (default: generated from the scenario's plant)")
    p.add_argument("--right-wheel", default=RIGHT_WHEEL, metavar="NAME",
                   help="its right wheel joint or actuator (default: %(default)s)")
    p.add_argument("--left-wheel", default=LEFT_WHEEL, metavar="NAME",
                   help="its left wheel joint or actuator (default: %(default)s)")
    p.add_argument("--base", default=BASE_BODY, metavar="BODY", help="its base body (default: %(default)s)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key (repeatable)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--figures", action="store_true", help="also write the paper's seven figures of the engine run")
    p.add_argument("--on-mismatch", choices=("refuse", "warn"), default="refuse",
                   help="a model with supports or actuators the planar model does not have: refuse it (default) "
                        "or run it with a warning (stderr and metrics.json)")


def run(args: argparse.Namespace) -> int:
    from .. import simulate as plant_simulate
    from .figures import DPI, engine_figure, overlay_figure
    from .loop import simulate

    r = simulate(args.scenario, args.controller, args.set, model=args.model, right_wheel=args.right_wheel,
                 left_wheel=args.left_wheel, base=args.base, on_mismatch=args.on_mismatch)
    for w in r.warnings:
        print(f"backstep: warning: {w}", file=sys.stderr)
    planar = plant_simulate(args.scenario, args.controller, args.set)
    os.makedirs(args.out, exist_ok=True)
    r.write_log_csv(os.path.join(args.out, "log.csv"))
    r.write_metrics_json(os.path.join(args.out, "metrics.json"))
    overlay_figure(r, planar).savefig(os.path.join(args.out, "fig_overlay.png"), dpi=DPI)
    engine_figure(r).savefig(os.path.join(args.out, "fig_engine.png"), dpi=DPI)
    if args.figures:
        from ..figures import save_all

        save_all([r], args.out, subtitle="MuJoCo")
    m, mp = r.metrics, planar.metrics
    iae, iae_p = m["position_iae_m_s"], mp["position_iae_m_s"]
    log = r.log
    print(f"{r.scenario} ({r.controller}) on {r.engine}: position IAE {iae:.4g} m s (planar plant {iae_p:.4g}, "
          f"{100 * (iae - iae_p) / iae_p:+.2f} %), max slip {max(log['slip_r'].max(), log['slip_l'].max()):.3g} m/s, "
          f"pitch [{_deg(log['pitch'].min()):.2f}, {_deg(log['pitch'].max()):.2f}] deg, "
          f"min caster/chassis load {log['normal_other'].min():.3g} N -> {args.out}")
    return 0



def _deg(x: float) -> float:
    import math

    return math.degrees(x)
