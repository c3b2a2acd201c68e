#!/usr/bin/env python3
"""Hand-made breakages of the core, each of which a test must catch (issue 20).

For each mutation: apply it to a header, compile the one test file that is
meant to catch it on its own (not the whole unity group), run that file's
tests, restore the header. Prints which tests failed; a mutation that no test
catches is reported as SURVIVED and makes the exit status 1.

  flock /tmp/backstep-cpu.lock tools/mutation-check.py [NAME...]

Needs g++, Eigen and GoogleTest (the build's Debian packages); writes only
into build/mutation-check/. The headers are restored even when a compile fails.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
INCLUDE = REPO / "include" / "backstep"
OUT = REPO / "build" / "mutation-check"
CXX = ["c++", "-std=c++17", "-O1", "-DEIGEN_RUNTIME_NO_MALLOC", f"-I{REPO}/tests", f"-I{REPO}/include",
       f"-I{REPO}/src", "-isystem", "/usr/include/eigen3", "-include", f"{REPO}/tests/support/eigen_checks.hpp",
       "-DGTEST_HAS_PTHREAD=1"]

# (name, header, text, replacement, test file, gtest filter)
MUTATIONS = [
    ("heading rotation of G, sign flipped", "adaptive_controller.hpp",
     "source_.sensitivity(dt), heading.minus(previous_heading_))",
     "source_.sensitivity(dt), previous_heading_.minus(heading))", "test_adaptive_wiring", "AdaptiveWiring*"),
    ("this period's dv_c/dalpha instead of the previous one's", "adaptive_controller.hpp",
     "tuner_.step(e, G, previous_dvc_dalpha_, dt)", "tuner_.step(e, G, command_gain_sensitivity(e, ref.v), dt)",
     "test_adaptive_wiring", "AdaptiveWiring*"),
    ("a clipped command row kept", "adaptive_controller.hpp",
     "previous_dvc_dalpha_.row(i) *= share;", "(void)share;", "test_adaptive_wiring", "AdaptiveWiring*"),
    ("leakage dropped", "gain_tuner.hpp",
     " + (p_.leakage * dt) * (gains_ - nominal_);", ";", "test_gain_tuner", "TunerLaw*"),
    ("gradient normalisation g0 dropped", "gain_tuner.hpp",
     "if (p_.gradient_scale > Scalar(0)) g /=", "if (p_.gradient_scale < Scalar(0)) g /=",
     "test_gain_tuner", "TunerLaw*"),
    ("dead zone dropped", "gain_tuner.hpp",
     "if ((p_.dead_zone.array() > Scalar(0)).any()) g *=", "if ((p_.dead_zone.array() < Scalar(0)).any()) g *=",
     "test_gain_tuner", "TunerLaw*"),
    ("reach threshold 5 cm -> 6 cm", "metrics.hpp",
     "double duration, double reach_threshold = 0.05)", "double duration, double reach_threshold = 0.06)",
     "test_metrics", "Metrics*"),
    ("reach band closed (<= instead of <)", "metrics.hpp",
     "if (!(ep < m_.reach_threshold))", "if (!(ep <= m_.reach_threshold))", "test_metrics", "Metrics*"),
    ("steady window the last 25 %", "metrics.hpp",
     "steady_start_(0.8 * duration)", "steady_start_(0.75 * duration)", "test_metrics", "Metrics*"),
    ("metrics from the controller's (measured) error", "simulation.hpp",
     "const Vec3<Scalar> e = tracking_error(Vec3<Scalar>(r.x_r, r.y_r, r.theta_r), Vec3<Scalar>(r.x, r.y, r.theta));",
     "const Vec3<Scalar> e(r.e_x, r.e_y, r.e_theta);",
     "test_closed_loop", "ClosedLoop.Metrics*"),
    ("direct model: input scaling dropped from G", "direct_model.hpp",
     "out_scale.asDiagonal() * jacobian_ * in_scale.asDiagonal();", "out_scale.asDiagonal() * jacobian_; (void)in_scale;",
     "test_direct_model", "DirectModel.Sens*"),
    ("float only: the network's exponential 1 % high", "vector_exp.hpp",
     "result = (-Eigen::Map<const Block>(x)).exp();",
     "result = (-Eigen::Map<const Block>(x)).exp(); if constexpr (std::is_same_v<Scalar, float>) result *= Scalar(1.01f);",
     "test_float_vs_double", "FloatVsDouble*"),
]


def support_objects() -> list[str]:
    objs = []
    for src, defs in (("test_paths.cpp", [f'-DBACKSTEP_SOURCE_DIR="{REPO}"', f'-DBACKSTEP_BINARY_DIR="{REPO}/build"',
                                         f'-DBACKSTEP_CLI_PATH="{REPO}/build/src/backstep"']),
                      ("allocation_counter.cpp", [])):
        obj = OUT / (src + ".o")
        if not obj.exists():
            subprocess.run(CXX + defs + ["-c", str(REPO / "tests" / "support" / src), "-o", str(obj)], check=True)
        objs.append(str(obj))
    return objs


def main(only: list[str]) -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    objs = support_objects()
    survived = 0
    for i, (name, header, text, replacement, test, gtest_filter) in enumerate(MUTATIONS):
        if only and not any(o in name for o in only):
            continue
        path = INCLUDE / header
        original = path.read_text()
        if original.count(text) != 1:
            print(f"?? {name}: the text to mutate is not in {header} once (the code changed: update this script)")
            survived += 1
            continue
        exe = OUT / f"mutant{i}"
        try:
            path.write_text(original.replace(text, replacement))
            build = subprocess.run(CXX + [str(REPO / "tests" / f"{test}.cpp"), *objs, "-o", str(exe), "-lgtest",
                                          "-lgtest_main", "-pthread"], capture_output=True, text=True)
        finally:
            path.write_text(original)
        if build.returncode != 0:
            print(f"?? {name}: the mutant does not compile\n{build.stderr[-1500:]}")
            survived += 1
            continue
        run = subprocess.run([str(exe), f"--gtest_filter={gtest_filter}"], capture_output=True, text=True)
        failed = sorted(set(re.findall(r"^\[  FAILED  \] ([\w/.]+)", run.stdout, re.M)))
        if failed:
            print(f"caught   {name} ({header}): {', '.join(failed)}")
        else:
            print(f"SURVIVED {name} ({header}): {test} {gtest_filter} passed")
            survived += 1
        sys.stdout.flush()
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
