#!/usr/bin/env python3
"""Run the firmware image on an emulated Cortex-M4F and check it.

Usage: firmware_run.py BUILD_DIR   (build.sh's output: arm/, host/)

1. QEMU's netduinoplus2 (an STM32F405: Cortex-M4 with the FPU, 168 MHz)
   runs arm/firmware.elf with semihosting for its console and
   `-icount shift=0,sleep=off`: every instruction is one nanosecond of
   virtual time, and the idle time in WFI between two SysTick interrupts is
   skipped, so the 2 x 5 x 120 s of the scenario (two references, five
   controllers; a run is named reference/controller) take seconds.
2. Its summary must pass (target_main.cpp) and agree with the host build of
   the same source (host/firmware_host) to TOLERANCE.
3. Cost: the image reports SysTick ticks (168 MHz) per period; a tick is
   1e9 / 168e6 = 5.95 ns = 5.95 instructions. Time on the chip assumes
   CPI cycles per instruction. Budget: adaptive-nn's worst step on either
   reference, at that CPI, within a fifth of a 1 kHz period (200 us).
4. Stack: the painted high-water mark of the ISR must stay within the
   static bound of SysTick_Handler (arm/stack_isr.txt) plus the
   exception frame, and the stack must not overflow.
5. arm/firmware_nofpu.elf (the FPU never enabled) must fail, with a NOCP
   UsageFault reported.
Exit status 0 when all hold. Writes the tables to arm/firmware_run.md.
"""
import os
import re
import struct
import subprocess
import sys
import time

CLOCK_HZ = 168e6          # the STM32F405's core clock, SysTick's clock in QEMU's model
NS_PER_INSTRUCTION = 1.0  # -icount shift=0
CPI = 1.5                 # assumed cycles per instruction on the real chip (see the README)
BUDGET_US = 1000.0 / 5    # 1 kHz loop, 5x margin
# The extended (FPU) exception frame: 26 words, and at most 4 B of alignment padding.
EXCEPTION_FRAME_BYTES = 104 + 4
# Host vs target: the same float code (-ffp-contract=off on both, Eigen's
# scalar paths on both), except libm (newlib's float sinf, cosf, expf, ...
# against glibc's), whose results differ in the last bit; the stable loop
# keeps that far below the precision the summary prints. Tolerance: 1e-4 of
# each quantity's scale (the 0.1 m error criterion, the 10 N m torque
# limit, the gain itself).
RTOL = 1e-4
SCALES = [0.1, 0.1, 10.0, 10.0, 10.0, None, None, None]  # None: relative to the value
QEMU_TIMEOUT_S = 300
FIELDS = ["last_error", "max_error_after_30s", "max_abs_torque", "torque_R", "torque_L", "K_x", "K_y", "K_theta"]


def qemu(elf, timeout):
    cmd = ["qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none", "-serial", "null",
           "-semihosting-config", "enable=on,target=native", "-icount", "shift=0,sleep=off", "-kernel", elf]
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
        return p.returncode, p.stdout, time.monotonic() - t0
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        return None, out, time.monotonic() - t0


def parse(text):
    summaries, bits, costs = {}, {}, {}
    for line in text.splitlines():
        m = re.match(r"^firmware (\S+): (.*)$", line)
        if m and not line.startswith(("firmware-", "firmware: ")):
            summaries[m.group(1)] = line
        m = re.match(r"^firmware-bits (\S+) ((?:[0-9a-f]{8} ?){8})$", line)
        if m:
            bits[m.group(1)] = [struct.unpack(">f", bytes.fromhex(h))[0] for h in m.group(2).split()]
        m = re.match(r"^firmware-cost (\S+) (.*)$", line)
        if m:
            kv = m.group(2).split()
            costs[m.group(1)] = {kv[i]: int(kv[i + 1]) for i in range(0, len(kv), 2)}
    return summaries, bits, costs


def static_bound(path):
    m = re.search(r"worst stack from \S+: (\d+) B", open(path).read())
    return int(m.group(1)) if m else None


def instructions(ticks):
    return ticks * (1e9 / CLOCK_HZ) / NS_PER_INSTRUCTION


def microseconds(ticks):
    return instructions(ticks) * CPI / CLOCK_HZ * 1e6


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "build-firmware"
    arm, host = os.path.join(out, "arm"), os.path.join(out, "host")
    failures = []

    rc, text, wall = qemu(os.path.join(arm, "firmware.elf"), QEMU_TIMEOUT_S)
    print(text, end="" if text.endswith("\n") else "\n")
    print(f"firmware-run: QEMU netduinoplus2 (Cortex-M4F), exit status {rc}, {wall:.1f} s wall")
    if rc != 0:
        failures.append(f"the image failed (QEMU exit status {rc})" if rc is not None
                        else f"the image did not finish within {QEMU_TIMEOUT_S} s")
    if "PASS" not in text.splitlines():
        failures.append("the image did not print PASS")
    summaries, bits, costs = parse(text)

    hp = subprocess.run([os.path.join(host, "firmware_host")], stdout=subprocess.PIPE, text=True)
    _, host_bits, _ = parse(hp.stdout)
    if hp.returncode != 0:
        failures.append("the host build failed its own run")

    print(f"firmware-run: target vs host build of the same source (tolerance {RTOL:g} of each quantity's scale):")
    if len(host_bits) != 10:
        failures.append(f"{len(host_bits)} summaries from the host build, expected 10 (2 references x 5 controllers)")
    for name, values in host_bits.items():
        if name not in bits:
            failures.append(f"{name}: no summary from the target")
            continue
        worst, worst_field, identical = 0.0, "", 0
        for field, scale, a, b in zip(FIELDS, SCALES, bits[name], values):
            tol = RTOL * (scale if scale is not None else max(abs(b), 1.0))
            identical += a == b
            if abs(a - b) / tol > worst:
                worst, worst_field = abs(a - b) / tol, f"{field}: {a:.7g} vs {b:.7g}"
            if not abs(a - b) <= tol:  # NaN fails too
                failures.append(f"{name}: {field} target {a!r} host {b!r} (tolerance {tol:g})")
        print(f"  {name:20s} {identical}/{len(FIELDS)} values bit-identical"
              + (f", largest difference {worst:.2g} of the tolerance ({worst_field})" if worst else ""))

    bound = static_bound(os.path.join(arm, "stack_isr.txt"))
    rows = ["| reference | controller | median step [instr] | worst step [instr] | median [µs] | worst [µs] "
            "| plant period, median / worst [instr] | ISR stack, measured [B] |",
            "|---|---|---|---|---|---|---|---|"]
    for name, c in costs.items():
        med, worst = c["step_ticks_median"], c["step_ticks_max"]
        reference, controller = name.split("/", 1)
        rows.append(f"| {reference} | {controller} | {instructions(med):,.0f} | {instructions(worst):,.0f} | {microseconds(med):.1f} "
                    f"| {microseconds(worst):.1f} | {instructions(c['plant_ticks_median']):,.0f} / "
                    f"{instructions(c['plant_ticks_max']):,.0f} | {c['isr_stack_bytes']} |")
        if c["stack_high_water_bytes"] >= c["stack_size_bytes"]:
            failures.append(f"{name}: the stack overflowed ({c['stack_size_bytes']} B)")
        if bound is not None and c["isr_stack_bytes"] > bound + EXCEPTION_FRAME_BYTES:
            failures.append(f"{name}: ISR stack {c['isr_stack_bytes']} B above the static bound "
                            f"{bound} + {EXCEPTION_FRAME_BYTES} B")
    table = "\n".join(rows)
    print(f"firmware-run: cost per control step (controller_update: reference sample, Controller::step, bookkeeping), "
          f"{CLOCK_HZ / 1e6:.0f} MHz, CPI {CPI} assumed; resolution one SysTick tick = {1e9 / CLOCK_HZ:.2f} instructions")
    print(table)
    hw = max((c["stack_high_water_bytes"] for c in costs.values()), default=0)
    isr = max((c["isr_stack_bytes"] for c in costs.values()), default=0)
    print(f"firmware-run: stack high-water {hw} B of {next(iter(costs.values()))['stack_size_bytes'] if costs else 0} B; "
          f"worst ISR depth {isr} B (static bound of SysTick_Handler {bound} B + 104 B exception frame, + 4 B padding allowed)")
    nn_runs = [name for name in costs if name.endswith("/adaptive-nn")]
    for name in nn_runs:
        t = microseconds(costs[name]["step_ticks_max"])
        print(f"firmware-run: budget: {name} worst step {t:.1f} us <= {BUDGET_US:.0f} us (1 kHz, 5x margin): "
              + ("met" if t <= BUDGET_US else "NOT met"))
        if t > BUDGET_US:
            failures.append(f"{name} worst step {t:.1f} us over the {BUDGET_US:.0f} us budget")
    if len(nn_runs) != 2:
        failures.append(f"cost lines for adaptive-nn on {len(nn_runs)} references, expected 2: {nn_runs}")
    with open(os.path.join(arm, "firmware_run.md"), "w") as f:
        f.write(table + "\n")

    # The deliberately broken image must be caught.
    rc, text, wall = qemu(os.path.join(arm, "firmware_nofpu.elf"), 60)
    caught = rc not in (0, None) and "NOCP" in text
    print(f"firmware-run: broken image (FPU not enabled): exit status {rc}, "
          f"{text.strip().splitlines()[-1] if text.strip() else 'no output'}: {'caught' if caught else 'NOT caught'}")
    if not caught:
        failures.append("the image with the FPU disabled was not reported as a failure")

    for f in failures:
        print(f"firmware-run: FAIL: {f}")
    print("firmware-run: " + ("PASS" if not failures else "FAIL"))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
