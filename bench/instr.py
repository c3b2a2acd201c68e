#!/usr/bin/env python3
"""callgrind instruction counts per step (make bench-instr).

For each controller and mode (control: Controller::step alone on the recorded
circular sequence; loop: Simulation::step = controller + 10 RK4 substeps),
runs bench/instr_driver.cpp under callgrind for N1 and N2 steps with
instrumentation only around the measured loop, and reports
Ir per step = (Ir(N2) - Ir(N1)) / (N2 - N1).
"""
import argparse
import concurrent.futures as cf
import json
import os
import re
import subprocess
import sys
import tempfile

CONTROLLERS = ["fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque"]
MODES = ["control", "loop"]


def ir(driver, controller, mode, n):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "callgrind.out")
        cmd = ["valgrind", "--tool=callgrind", "--instr-atstart=no", f"--callgrind-out-file={out}",
               driver, controller, mode, str(n)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"instr: {' '.join(cmd)} failed:\n{p.stderr}")
        m = re.search(r"allocations (\d+)", p.stdout)
        allocs = int(m.group(1)) if m else None
        with open(out) as f:
            text = f.read()
        # "totals:" is the sum over the run; "summary:" can read 0 with --instr-atstart=no.
        m = re.search(r"^totals:\s+(\d+)", text, re.M) or re.search(r"^summary:\s+(\d+)", text, re.M)
        if not m:
            sys.exit(f"instr: no totals in callgrind output of {cmd}")
        return int(m.group(1)), allocs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--driver", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--n1", type=int, default=1000)
    ap.add_argument("--n2", type=int, default=3000)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    jobs = [(c, m, n) for c in CONTROLLERS for m in MODES for n in (a.n1, a.n2)]
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        res = dict(zip(jobs, ex.map(lambda j: ir(a.driver, *j), jobs)))
    rows = []
    for c in CONTROLLERS:
        row = {"controller": c}
        for m in MODES:
            (i1, al1), (i2, al2) = res[(c, m, a.n1)], res[(c, m, a.n2)]
            row[f"{m}_ir_per_step"] = (i2 - i1) / (a.n2 - a.n1)
            row[f"{m}_allocations_per_step"] = (al2 - al1) / (a.n2 - a.n1) if al1 is not None else None
        rows.append(row)
    print(f"callgrind Ir per step, (Ir(N2) - Ir(N1)) / (N2 - N1), N1 = {a.n1}, N2 = {a.n2}")
    print(f"{'controller':<20} {'Controller::step':>17} {'Simulation::step':>17} {'allocs/step':>12}")
    for r in rows:
        print(f"{r['controller']:<20} {r['control_ir_per_step']:>17.1f} {r['loop_ir_per_step']:>17.1f} "
              f"{max(r['control_allocations_per_step'], r['loop_allocations_per_step']):>12g}")
    with open(a.out, "w") as f:
        json.dump({"n1": a.n1, "n2": a.n2, "unit": "instructions (Ir) per step", "rows": rows}, f, indent=2)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
