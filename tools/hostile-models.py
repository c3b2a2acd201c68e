#!/usr/bin/env python3
"""The MuJoCo loop against robot models and runs it cannot carry faithfully (issue 35): each
case through the CLI (`python -m backstep mujoco`) in a child process, its one message, exit
code, wall time and peak memory, as the table of docs/reliability.md ("Hostile robot models").

    .venv/bin/python tools/hostile-models.py [--markdown]

tests/python/test_mujoco.py holds each refusal and error itself; this measures them as a user
meets them.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ROOT / "config" / "robots"
SCENARIOS = ROOT / "config" / "scenarios"
SMALL = ["--right-wheel", "drive_R", "--left-wheel", "drive_L", "--base", "base_link"]
NOSE_WHEEL = """      <body name="nose_wheel" pos="0.18 0 -0.05">
        <joint name="nose_hinge" type="hinge" axis="0 1 0"/>
        <geom name="nose_tyre" type="cylinder" size="0.02 0.01" euler="90 0 0" friction="0.9 0.005 0.0001"/>
      </body>
"""


def variant(tmp: Path, name: str, nose_wheel: bool = False, ctrlrange: float = 0.0) -> Path:
    xml = (ROBOTS / "small_wheels.xml").read_text()
    if nose_wheel:
        xml = xml.replace('      <body name="wheel_R"', NOSE_WHEEL + '      <body name="wheel_R"', 1)
    if ctrlrange:
        xml = xml.replace('gear="2"/>', f'gear="2" ctrlrange="{-ctrlrange} {ctrlrange}"/>')
    path = tmp / f"{name}.xml"
    path.write_text(xml)
    return path


def cases(tmp: Path):
    nose = variant(tmp, "nose_wheel", nose_wheel=True)
    weak = variant(tmp, "weak_motors", ctrlrange=1.0)
    small = str(ROBOTS / "small_wheels.yaml")
    yield ("a third wheel on the floor (a hinged nose wheel with friction)",
           [small, "--model", str(nose), *SMALL, "--set", "duration=2"])
    yield ("the same with `--on-mismatch warn` (runs; the warning on stderr and in metrics.json)",
           [small, "--model", str(nose), *SMALL, "--set", "duration=2", "--on-mismatch", "warn"])
    yield ("motors limited to 2 N m at the wheel (ctrlrange), torque_max 3.5",
           [small, "--model", str(weak), *SMALL, "--set", "duration=2", "--set", "controller.wheel_pd.torque_max=3.5"])
    yield ("the rectangle without the physical limits: the robot skids and rolls over",
           [str(SCENARIOS / "rectangular.yaml"), "--controller", "fixed", "--set", "duration=17"])


def run(args, out: Path):
    cmd = [sys.executable, "-m", "backstep", "mujoco", *args, "--out", str(out)]
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    seconds = time.monotonic() - t0
    peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024  # the largest child so far
    lines = [line for line in p.stderr.strip().splitlines() if line]
    return p.returncode, lines, seconds, peak_mib


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--markdown", action="store_true", help="print the table's rows")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (what, args) in enumerate(cases(Path(tmp))):
            code, lines, seconds, peak = run(args, Path(tmp) / f"out{i}")
            said = lines[-1] if lines else "(no message)"
            rows.append((what, said.replace("|", "\\|"), code, seconds, peak))
            if not a.markdown:
                print(f"{what}\n  exit {code}, {seconds:.1f} s, {peak:.0f} MiB: {said}")
    if a.markdown:
        for what, said, code, seconds, peak in rows:
            print(f"| {what} | {said} | {code} | {seconds:.1f} s | {peak:.0f} MiB |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
