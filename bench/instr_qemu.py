#!/usr/bin/env python3
"""Instructions per step under QEMU's user-mode emulator (make bench-instr-arm64).

The same drivers (bench/qemu/CMakeLists.txt) built for aarch64 and for the
host (x86-64), each run under its QEMU (qemu-aarch64 -L SYSROOT,
qemu-x86_64 -cpu max) with the instruction-counting plugin
(bench/qemu_insn_count.c), which counts every guest instruction of the
process. Per step = (I(N2) - I(N1)) / (N2 - N1): what runs once (loading,
setup, adaptive-nn's pre-training, teardown) cancels.

  Controller::step and Simulation::step (backstep_instr, as make bench-instr's
      callgrind counts on x86-64), each controller;
  the batch kernel per robot-period (backstep_batch_instr: ROBOTS runs of the
      circular scenario, P1 and P2 periods), each kernel of each architecture:
      aarch64 baseline and neon, x86-64 sse2 and avx2 (QEMU 7.2's TCG has no
      AVX-512).

    python3 bench/instr_qemu.py --build build-arm64-bench --plugin build-arm64-bench/libqemu_insn_count.so \\
        --out out/bench/instructions-arm64.json
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys
import tempfile

CONTROLLERS = ["fixed", "adaptive-exact", "adaptive-nn", "computed-torque", "nn-computed-torque"]
BATCH_CONTROLLERS = ["fixed", "adaptive-exact", "adaptive-nn"]
ARCHES = {
    # name: (build subdirectory, emulator command, batch kernels)
    "aarch64": ("aarch64", ["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu"], ["baseline", "neon"]),
    "x86-64": ("x86-64", ["qemu-x86_64", "-cpu", "max"], ["sse2", "avx2"]),
}


def count(emulator, plugin, argv):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "count.txt")
        cmd = emulator + ["-plugin", f"{plugin},out={out}"] + argv
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"instr_qemu: {' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}{p.stderr}")
        with open(out) as f:
            words = f.read().split()
        if len(words) != 2 or words[0] != "instructions":
            sys.exit(f"instr_qemu: no count from {' '.join(cmd)}")
        return int(words[1]), p.stdout.strip()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True, help="holds aarch64/ and x86-64/ (bench/qemu/CMakeLists.txt)")
    ap.add_argument("--plugin", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--n1", type=int, default=1000)
    ap.add_argument("--n2", type=int, default=3000)
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--p1", type=int, default=200)
    ap.add_argument("--p2", type=int, default=600)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--arch", action="append", choices=sorted(ARCHES), help="default: both")
    a = ap.parse_args()
    plugin = os.path.abspath(a.plugin)
    jobs = []
    for arch in a.arch or list(ARCHES):
        sub, emulator, kernels = ARCHES[arch]
        bindir = os.path.join(a.build, sub)
        for c in CONTROLLERS:
            for mode in ("control", "loop"):
                for n in (a.n1, a.n2):
                    jobs.append((arch, "step", c, mode, n, emulator,
                                 [os.path.join(bindir, "backstep_instr"), c, mode, str(n)]))
        for c in BATCH_CONTROLLERS:
            for k in kernels:
                for p in (a.p1, a.p2):
                    jobs.append((arch, "batch", c, k, p, emulator,
                                 [os.path.join(bindir, "backstep_batch_instr"), c, k, str(a.robots), str(p)]))
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        counts = dict(zip([j[:5] for j in jobs], ex.map(lambda j: count(j[5], plugin, j[6]), jobs)))
    result = {"unit": "guest instructions (QEMU TCG plugin) per step",
              "n1": a.n1, "n2": a.n2, "robots": a.robots, "p1": a.p1, "p2": a.p2, "arches": {}}
    for arch in a.arch or list(ARCHES):
        _, _, kernels = ARCHES[arch]
        steps = []
        for c in CONTROLLERS:
            row = {"controller": c}
            for mode in ("control", "loop"):
                (i1, _), (i2, _) = counts[(arch, "step", c, mode, a.n1)], counts[(arch, "step", c, mode, a.n2)]
                row[f"{mode}_per_step"] = (i2 - i1) / (a.n2 - a.n1)
            steps.append(row)
        batch = []
        for c in BATCH_CONTROLLERS:
            for k in kernels:
                (i1, _), (i2, said) = counts[(arch, "batch", c, k, a.p1)], counts[(arch, "batch", c, k, a.p2)]
                batch.append({"controller": c, "kernel": k, "driver": said,
                              "per_robot_period": (i2 - i1) / (a.robots * (a.p2 - a.p1))})
        result["arches"][arch] = {"steps": steps, "batch": batch}
    print(f"instructions under QEMU (plugin bench/qemu_insn_count.c), (I(N2) - I(N1)) / (N2 - N1), "
          f"N = {a.n1}, {a.n2}; batch: {a.robots} robots, {a.p1} and {a.p2} periods")
    arches = list(result["arches"])
    print(f"{'controller':<20}" + "".join(f" {arch + ' ' + m:>28}" for arch in arches
                                          for m in ("Controller::step", "Simulation::step")))
    for i, c in enumerate(CONTROLLERS):
        print(f"{c:<20}" + "".join(f" {result['arches'][arch]['steps'][i][m + '_per_step']:>28.1f}"
                                   for arch in arches for m in ("control", "loop")))
    print(f"{'batch, per robot-period':<24} {'kernel':>10} {'instructions':>14}")
    for arch in arches:
        for r in result["arches"][arch]["batch"]:
            print(f"{arch + ' ' + r['controller']:<24} {r['kernel']:>10} {r['per_robot_period']:>14.1f}")
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(result, f, indent=2)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
