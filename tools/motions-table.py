#!/usr/bin/env python3
"""The table of docs/results/motions.md (issue 13): every
controller on every scenario of config/motions/, from the CLI's log and
metrics. Converged: the final true pose error within 1 cm and 1 degree.

    ./tools/motions-table.py build/src/backstep [--out out/motions]
"""
import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys

CONTROLLERS = ["fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque", "pure-pursuit"]


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def final_error(log_csv):
    with open(log_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    last = rows[-1]
    dx, dy = float(last["x_r"]) - float(last["x"]), float(last["y_r"]) - float(last["y"])
    return math.hypot(dx, dy), abs(wrap(float(last["theta_r"]) - float(last["theta"])))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cli", help="path of the backstep CLI")
    ap.add_argument("--out", default="out/motions", help="directory for the runs")
    ap.add_argument("--config-dir", default=str(pathlib.Path(__file__).resolve().parent.parent / "config" / "motions"))
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    print("| scenario | controller | converged | final position error [mm] | final heading error [deg] | position IAE [m s] |")
    print("|---|---|---|---|---|---|")
    for scenario in sorted(pathlib.Path(a.config_dir).glob("*.yaml")):
        for c in CONTROLLERS:
            d = out / scenario.stem / c
            r = subprocess.run([a.cli, "run", str(scenario), "--controller", c, "--out", str(d)],
                               capture_output=True, text=True)
            if r.returncode != 0:
                print(f"{scenario}: {c}: {r.stderr.strip()}", file=sys.stderr)
                return 1
            pos, head = final_error(d / "log.csv")
            iae = json.loads((d / "metrics.json").read_text())["metrics"]["position_iae_m_s"]
            ok = "yes" if pos < 0.01 and head < math.radians(1) else "no"
            print(f"| {scenario.stem} | {c} | {ok} | {pos * 1e3:.2f} | {math.degrees(head):.2f} | {iae:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
