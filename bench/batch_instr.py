#!/usr/bin/env python3
"""callgrind instructions per robot-period of backstep.simulate_batch (make bench-batch-instr).

One Python process under callgrind; only the inside of the C++ simulate_batch
is counted (--toggle-collect) and a profile is dumped after each call
(--dump-after). For each kernel and controller two calls of the same robots
with N1 and N2 periods give Ir per robot-period = (Ir(N2) - Ir(N1)) / (runs (N2 - N1)):
construction, pre-training and everything else per run cancels. Valgrind has
no AVX-512, so the kernels counted are SSE2 and AVX2 (the AVX-512 one is the
AVX2 source with wider vectors). The scalar Simulation::step is `make bench-instr`.

    python bench/batch_instr.py [--runs 64] [--out out/bench/batch-instr.json]
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys
import tempfile

ISAS = ("sse2", "avx2")
CONTROLLERS = ("fixed", "adaptive-exact", "adaptive-nn")

CHILD = r"""
import os, sys, numpy as np, backstep
runs, n1, n2, scenario = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
rng = np.random.default_rng(14)
base = backstep.load_scenario(scenario)
T = base.control_period
poses = [[float(base.initial_pose[0] + rng.uniform(-1, 1)), float(base.initial_pose[1] + rng.uniform(-1, 1)),
          float(rng.uniform(-3, 3))] for _ in range(runs)]
def configs(n):
    return [backstep.scenario_config(scenario, {"initial_pose": p, "duration": n * T}) for p in poses]
short, long_ = configs(n1), configs(n2)
backstep.simulate_batch(short[:1], "adaptive-nn")  # the pre-training (dump 1, not used)
for isa in %r:
    os.environ["BACKSTEP_BATCH_ISA"] = isa
    for controller in %r:
        backstep.simulate_batch(short, controller)
        backstep.simulate_batch(long_, controller)
""" % (ISAS, CONTROLLERS)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="config/scenarios/circular.yaml")
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--n1", type=int, default=100)
    ap.add_argument("--n2", type=int, default=300)
    ap.add_argument("--out")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "callgrind.out")
        cmd = ["valgrind", "--tool=callgrind", "--collect-atstart=no", "--toggle-collect=*simulate_batch*",
               "--dump-after=*simulate_batch*", f"--callgrind-out-file={out}",
               sys.executable, "-c", CHILD, str(a.runs), str(a.n1), str(a.n2), a.scenario]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"batch_instr: {' '.join(cmd[:6])} ... failed:\n{p.stderr[-3000:]}")
        dumps = sorted(glob.glob(out + ".*"), key=lambda f: int(f.rsplit(".", 1)[1]))
        totals = []
        for f in dumps:
            with open(f) as fh:
                m = re.search(r"^totals:\s+(\d+)", fh.read(), re.M)
            totals.append(int(m.group(1)) if m else 0)
    calls = 1 + 2 * len(ISAS) * len(CONTROLLERS)
    # callgrind may also write a final dump (the rest of the run, nothing collected): keep the first `calls`
    if len(totals) < calls:
        sys.exit(f"batch_instr: {len(totals)} profiles, expected {calls}")
    rows, i = [], 1
    print(f"callgrind Ir per robot-period of simulate_batch, ({a.runs} robots, N1 = {a.n1}, N2 = {a.n2} periods)")
    for isa in ISAS:
        for controller in CONTROLLERS:
            per = (totals[i + 1] - totals[i]) / (a.runs * (a.n2 - a.n1))
            rows.append({"isa": isa, "controller": controller, "ir_per_robot_period": per})
            print(f"  {isa:<5} {controller:<15} {per:10.1f}")
            i += 2
    if a.out:
        os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
        with open(a.out, "w") as f:
            json.dump({"runs": a.runs, "n1": a.n1, "n2": a.n2, "unit": "instructions (Ir) per robot-period",
                       "rows": rows}, f, indent=2)
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
