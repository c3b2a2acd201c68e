#!/usr/bin/env python3
"""Hostile sweep files (issue 35): run each through `python -m backstep sweep` and measure it.

    .venv/bin/python tools/hostile-sweeps.py               # the table of docs/reliability.md ("Hostile sweep files")
    .venv/bin/python tools/hostile-sweeps.py --plan-bytes  # what a planned run holds (spec.PLAN_BYTES_PER_RUN)

Each case is a sweep file that once took the machine down or hung: a grid of
10⁹ runs, a YAML alias bomb, `10 ** 10 ** 10` in an expression, a string
multiplied by 10¹¹, ... Each must now be one error line `FILE:LINE: KEY: ...`
and exit code 2, in about the time Python takes to start, in bounded memory.
The child runs in its own session with a wall-clock timeout and (Linux) an
address-space limit, so a case that regresses is killed, not the machine;
its peak resident memory comes from wait4(). tests/python/test_sweep_hostile.py
runs the same cases (it imports this file).
"""

from __future__ import annotations

import argparse
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "config" / "scenarios"
TIMEOUT_S = 30.0  # a case still running then is killed (and fails)
ADDRESS_SPACE = 1 << 30  # RLIMIT_AS of the child [bytes]: a sweep's start needs about 450 MB of it

BASE = """\
seed: 1
scenarios: {{circular: {scenarios}/circular.yaml}}
controllers: [fixed]
overrides: {{duration: 1.0}}
{extra}categories:
{category}
"""


def _mass(expression: str) -> str:
    """A category whose one override is `expression`."""
    return f"  mass:\n    parameters: {{s: [1.0]}}\n    overrides: {{plant.mass_scale: \"{expression}\"}}"


def _alias_bomb(levels: int = 9, width: int = 10) -> str:
    """The billion laughs: level k is `width` aliases of level k - 1, so the last expands to width^levels values."""
    out = [f"l0: &l0 [{', '.join(['x'] * width)}]"]
    for k in range(1, levels):
        out.append(f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * width)}]")
    return "\n".join(out) + "\n"


@dataclass(frozen=True)
class Case:
    name: str  # the table's "input" column
    category: str  # the categories: block
    extra: str = ""  # top-level lines before categories:
    args: Sequence[str] = ()
    line_of: str = ""  # the error's line: the first line of the file containing this text ("": none)
    message: str = ""  # what the error says after "FILE:LINE: " (a prefix of it)
    path: str = ""  # run this file instead of writing one (/dev/zero)

    def text(self, scenarios: Path = SCENARIOS) -> str:
        return BASE.format(scenarios=scenarios, extra=self.extra, category=self.category)

    def line(self, text: str) -> int:
        if not self.line_of:
            return 0
        return next(i for i, s in enumerate(text.splitlines(), 1) if self.line_of in s)

    def where(self, path: Path, line: int) -> str:
        """How the error line starts: ``FILE:LINE: `` (``FILE: `` when it names no line)."""
        return f"{path}:{line}: " if line else f"{path}: "


_GRID = ("  huge:\n    parameters:\n" + "".join(f"      {p}: {{linspace: [0.5, 2.0, 1000]}}\n" for p in "abc") +
         "    overrides: {plant.mass_scale: a * b * c}")

CASES: List[Case] = [
    Case("for comparison: a misspelt key (`sead: 1`)", _mass("s"), extra="sead: 1\n", line_of="sead:",
         message="sead: unknown key; did you mean seed?"),
    Case("a grid of 10⁹ runs (three linspaces of 1000)", _GRID, line_of="huge:",
         message="categories.huge: the sweep has 1,000,000,000 runs, more than --max-runs 1,000,000; this category "
                 "has 1,000,000,000 (1000 x 1000 x 1000 grid points x 1 sample x 1 scenario x 1 controller). "
                 "Planning them would take about 1.1 TB of memory before the first run"),
    Case("the same with `--max-runs 10000000000` under a 1 GiB address-space limit", _GRID,
         args=("--max-runs", "10000000000"), line_of="huge:",
         message="categories.huge: planning the sweep's 1,000,000,000 runs would take about 1.1 TB of memory, more "
                 "than the "),
    Case("one linspace of 10⁹ values",
         "  huge:\n    parameters: {a: {linspace: [0.5, 2.0, 1000000000]}}\n    overrides: {plant.mass_scale: a}",
         line_of="linspace", message="categories.huge.parameters.a.linspace[2]: = 1,000,000,000: more grid values "
                                  "than the 1,000,000 runs --max-runs allows"),
    Case("10¹² samples", "  huge:\n    parameters: {a: {uniform: [0.5, 2.0]}}\n    samples: 1000000000000\n"
                         "    overrides: {plant.mass_scale: a}",
         line_of="huge:", message="categories.huge: the sweep has 1,000,000,000,000 runs"),
    Case("a YAML alias bomb (9 levels of 10 aliases: 10⁹ values)", _mass("s"), extra=_alias_bomb(),
         line_of="l4:", message="l4[7][8][8][8][2]: the document expands to more than 100000 values (each YAML "
                                "alias expands to a copy of its anchor)"),
    Case("an anchor that contains its own alias (`&a [*a]`)", _mass("s"), extra="loop: &a [*a]\n",
         line_of="loop:", message="loop[0][0][0][0][0][0][0]: nested more than 64 levels deep"),
    Case("10 000 nested brackets", _mass("s"), extra="deep: " + "[" * 10000 + "]" * 10000 + "\n",
         line_of="deep:", message="nested more than 64 levels deep"),
    Case("`10 ** 10 ** 10` in an override", _mass("10 ** 10 ** 10"), line_of="plant.mass_scale",
         message="categories.mass.overrides.plant.mass_scale: with s = 1: '10 ** 10 ** 10': 10 ** 10000000000 is "
                 "beyond ±2^63"),
    Case("`'x' * 10 ** 11` in an override", _mass("'x' * 10 ** 11"), line_of="plant.mass_scale",
         message="categories.mass.overrides.plant.mass_scale: \"'x' * 10 ** 11\": \"'x'\" is not a number"),
    Case("`round(s, -10 ** 8)` (10^(10^8) inside round)", _mass("round(s, -10 ** 8)"), line_of="plant.mass_scale",
         message="categories.mass.overrides.plant.mass_scale: with s = 1: 'round(s, -10 ** 8)': round's digits "
                 "must be an integer within ±400"),
    Case("`/dev/zero` as the sweep file (endless)", "", path="/dev/zero",
         message="more than 16,777,216 characters: not a sweep file"),
    Case("5 000 nested minus signs", _mass("-" * 5000 + "s"), line_of="plant.mass_scale",
         message="categories.mass.overrides.plant.mass_scale: '-----"),
]


@dataclass
class Result:
    code: Optional[int]  # None: killed at the timeout
    stderr: str
    seconds: float
    peak_mib: float  # the child's peak resident memory


def _limit(address_space: int) -> None:
    if address_space and sys.platform.startswith("linux"):
        resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))


def run(path: Path, args: Sequence[str] = (), timeout: float = TIMEOUT_S, address_space: int = ADDRESS_SPACE,
        out: Optional[Path] = None) -> Result:
    """`python -m backstep sweep PATH --out DIR ARGS` in a child with a timeout and an address-space limit
    (DIR: `out`, else PATH's directory's out/)."""
    out = out or path.parent / "out"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}  # no per-thread buffers
    with tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "backstep", "sweep", str(path), "--out", str(out), *args],
                                stdout=subprocess.DEVNULL, stderr=err, env=env, start_new_session=True,
                                preexec_fn=lambda: _limit(address_space))
        code: Optional[int] = None
        while True:  # wait4 gives this child's own peak memory, which subprocess's wait does not
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                code = os.waitstatus_to_exitcode(status)
                break
            if time.perf_counter() - t0 > timeout:
                os.killpg(proc.pid, signal.SIGKILL)
                pid, status, usage = os.wait4(proc.pid, 0)
                break
            time.sleep(0.01)
        seconds = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
        err.seek(0)
        return Result(code, err.read().decode(errors="replace"), seconds, usage.ru_maxrss / 1024)


def run_case(case: Case, directory: Path, **kwargs) -> "tuple[Path, int, Result]":
    """Write the case's sweep file into `directory` and run it: (its path, the line its error names, result)."""
    if case.path:
        return Path(case.path), 0, run(Path(case.path), case.args, out=directory / "out", **kwargs)
    path = directory / "sweep.yaml"
    text = case.text()
    path.write_text(text)
    return path, case.line(text), run(path, case.args, **kwargs)


def table() -> str:
    rows = ["| input | message (after `backstep: error: FILE:LINE: `, `FILE: ` without a line) | exit code | time | "
            "peak memory |",
            "|---|---|---|---|---|"]
    for case in CASES:
        with tempfile.TemporaryDirectory() as d:
            path, line, r = run_case(case, Path(d))
        msg = r.stderr.strip().replace(f"backstep: error: {case.where(path, line)}", "").replace(f"{path}", "FILE")
        if len(msg) > 160:
            msg = msg[:157] + "..."
        code = "killed" if r.code is None else str(r.code)
        rows.append(f"| {case.name} | {msg.replace('|', '∣')} | {code} | {r.seconds:.2f} s | {r.peak_mib:.0f} MiB |")
    return "\n".join(rows)


def plan_bytes() -> None:
    """make_plan's peak traced memory per run for the default study (spec.PLAN_BYTES_PER_RUN)."""
    import tracemalloc

    from backstep.sweep import load_sweep, make_plan

    spec = load_sweep(REPO / "config" / "sweeps" / "robustness.yaml")
    tracemalloc.start()
    plan = make_plan(spec, validate=False)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(f"{plan.runs} runs: make_plan's peak {peak / 1e6:.1f} MB, {peak / plan.runs:.0f} bytes a run")


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--plan-bytes", action="store_true", help="measure what a planned run holds instead")
    a = p.parse_args(argv)
    if a.plan_bytes:
        plan_bytes()
    else:
        print(table())
    return 0


if __name__ == "__main__":
    sys.exit(main())
