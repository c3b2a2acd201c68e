#!/usr/bin/env python3
"""Hand-made breakages of the core and of the sweep engine, each of which a test must catch (issues 20, 33).

A C++ mutant is applied to a copy of include/ (build/mutation-check/include/), the one test file
meant to catch it is compiled on its own against that copy (not the whole unity group) and its
tests run. A Python mutant is applied to a copy of the installed package (build/mutation-check/
python/backstep/, the source file mutated), and its pytest file runs with that copy first on
PYTHONPATH (the Dask workers it starts inherit it). The source tree is never modified, so other
builds in the same checkout never see a mutant.

Prints, per mutant, which tests failed and how long the build and the tests took, then the
table (Markdown, as docs/mutation.md shows it). A mutant that no test catches is SURVIVED, one
whose text is no longer in its file (the code changed: update this script) or that does not
compile is ??; either makes the exit status 1.

  make mutation                                   every mutant (mk/mutation.mk)
  tools/mutation-check.py [--baseline] [NAME...]  those whose name contains a NAME

--baseline also runs each test unmutated first: a mutant only counts as caught by a test that
passes without it. Needs g++, Eigen and GoogleTest (the build's Debian packages) and, for the
Python mutants, the package installed in .venv (`make python`, the sweep's packages: `make
sweep-deps`); writes only into build/mutation-check/.
"""

from __future__ import annotations

import filecmp
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
INCLUDE = REPO / "include"
PACKAGE = REPO / "bindings" / "python" / "backstep"
OUT = REPO / "build" / "mutation-check"
PYTHON = os.environ.get("PY", str(REPO / ".venv" / "bin" / "python"))
CXX = ["c++", "-std=c++17", "-O1", "-DEIGEN_RUNTIME_NO_MALLOC", f"-I{REPO}/tests", f"-I{OUT}/include",
       f"-I{REPO}/include", f"-I{REPO}/src", "-isystem", "/usr/include/eigen3", "-include",
       f"{REPO}/tests/support/eigen_checks.hpp", "-DGTEST_HAS_PTHREAD=1"]

# (name, file, text, replacement, test, filter). file: a header of include/backstep/, or a .py
# file of the package (bindings/python/backstep/). test: a tests/ C++ file (gtest filter) or a
# tests/python/ file (pytest -k expression).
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
     "const Vec3<Scalar> e = true_tracking_error(r);", "const Vec3<Scalar> e(r.e_x, r.e_y, r.e_theta);",
     "test_closed_loop", "ClosedLoop.Metrics*"),
    ("direct model: input scaling dropped from G", "direct_model.hpp",
     "out_scale.asDiagonal() * jacobian_ * in_scale.asDiagonal();", "out_scale.asDiagonal() * jacobian_; (void)in_scale;",
     "test_direct_model", "DirectModel.Sens*"),
    ("float only: the network's exponential 1 % high", "vector_exp.hpp",
     "result = (-Eigen::Map<const Block>(x)).exp();",
     "result = (-Eigen::Map<const Block>(x)).exp(); if constexpr (std::is_same_v<Scalar, float>) result *= Scalar(1.01f);",
     "test_float_vs_double", "FloatVsDouble*"),
    # issue 33
    ("tuner: d(omega_c)/dK_theta with v_r, not |v_r|", "gain_tuner.hpp",
     "(v_r < Scalar(0) ? -v_r : v_r) * s;", "v_r * s;", "test_gain_tuner", "GainGradient*"),
    ("watchdog brakes at 2 x accel_max", "watchdog.hpp",
     "p_((throw_if_invalid(p.validate()), p))",
     "p_((throw_if_invalid(p.validate()), [&p] { WatchdogParams<Scalar> q = p; q.deceleration *= Scalar(2); return q; }()))",
     "test_motions", "*Watchdog*"),
    ("odometry ignores the encoder ticks", "sensors.hpp",
     "odometry_ = integrate_arc(odometry_, wheel_to_body(g, Vec2<Scalar>(measured_change / period_)), period_);",
     "odometry_ = integrate_arc(odometry_, wheel_to_body(g, Vec2<Scalar>(wheel_angle_change / period_)), period_);",
     "test_sensors", "Sensors/*"),
    ("physical dv_c/dt bound never applied", "kanayama.hpp",
     "const Scalar clipped = lo <= hi ? std::min(std::max(c[0], lo), hi) : c[0];",
     "const Scalar clipped = c[0]; (void)lo; (void)hi;",
     "test_traction_limits", "TractionLimitsClosedLoop.TheCommandRate*"),
    ("latency predictor: model-error correction dropped", "latency_compensation.hpp",
     "predicted.template tail<2>() += correction_;", "(void)correction_;",
     "test_latency_compensation", "LatencyCorrection*"),
    ("--resume keeps a part file of another sweep", "sweep/store.py",
     'raise ValueError("written by another sweep")', "pass",
     "python/test_sweep_resume.py", "another_sweep"),
    ("--resume into a directory whose sweep file changed (fingerprint check dropped)", "sweep/engine.py",
     'if manifest.data.get("fingerprint") != plan.fingerprint:', "if False:",
     "python/test_sweep_resume.py", "sweep_file_changed"),
    ("--resume recomputes every batch", "sweep/engine.py",
     "todo = [b for b in plan.batches if b.index not in done]", "todo = list(plan.batches)",
     "python/test_sweep_resume.py", "only_the_batches"),
    # issue 33, the last round's code: the real loop, the motions, the peers, the batch, the engine loop
    ("reversing: the paper's v_r K_theta sin e_theta backwards", "kanayama.hpp",
     "const Scalar heading = v_r < Scalar(0) ? -(k.k_theta * s) : k.k_theta * s;",
     "const Scalar heading = k.k_theta * s;",
     "test_motions", "Motions/*.LyapunovDecreasesForBothSigns*:Motions/*.ReverseKinematic*"),
    ("jerk limit: twice the jerk per period", "kanayama.hpp",
     "r = std::min(std::max(r, rate_[i] - jdt), rate_[i] + jdt);",
     "r = std::min(std::max(r, rate_[i] - Scalar(2) * jdt), rate_[i] + Scalar(2) * jdt);",
     "test_motions", "Motions/*.Jerk*"),
    ("posture: no hysteresis (leaves the goal band at 1x, not 2x)", "kanayama.hpp",
     "else if (rho > Scalar(2) * posture_.position_tolerance || heading > Scalar(2) * posture_.heading_tolerance)",
     "else if (rho > Scalar(1) * posture_.position_tolerance || heading > Scalar(1) * posture_.heading_tolerance)",
     "test_posture_law", "PostureLaw/*"),
    ("posture: flips at |alpha| > pi/2, not 2 pi/3", "kanayama.hpp",
     "else if (std::abs(posture_coordinates(error, direction_now)[1]) > Scalar(2.0943951023931957))",
     "else if (std::abs(posture_coordinates(error, direction_now)[1]) > Scalar(1.5707963267948966))",
     "test_posture_law", "PostureLaw/*"),
    ("posture: always forwards (the direction's V never compared)", "kanayama.hpp",
     "direction_now = vb < vf ? Scalar(-1) : Scalar(1);",
     "direction_now = Scalar(1); (void)vb; (void)vf;",
     "test_posture_law", "PostureLaw/*"),
    ("actuator: the lag decays over a whole substep per half substep", "plant.hpp",
     "const Scalar decay = act.lagged() ? std::exp(-half / act.time_constant) : Scalar(0);",
     "const Scalar decay = act.lagged() ? std::exp(-h / act.time_constant) : Scalar(0);",
     "test_actuator", "Actuator/*.Lag*:ActuatorOrder.*"),
    ("actuator: the stall torque at every wheel speed (no torque-speed line)", "plant.hpp",
     "driving ? stall_torque * std::max(Scalar(0), Scalar(1) - std::abs(wheel_speed) / no_load_speed) : stall_torque;",
     "((void)driving, stall_torque);",
     "test_actuator", "Actuator/*.TorqueSpeed*"),
    ("pose filter: dead reckoning without the measured velocity", "pose_filter.hpp",
     "have_estimate_ ? integrate_arc(estimate_, velocity_, dt)",
     "have_estimate_ ? integrate_arc(estimate_, Vec2<Scalar>(Vec2<Scalar>::Zero()), dt)",
     "test_noise_robustness", "PoseFilter.*"),
    ("fixed waypoints: one waypoint over the capacity accepted", "trajectory.hpp",
     "if (count > Capacity) return", "if (count > Capacity + 1) return",
     "test_fixed_waypoints", "FixedWaypoints/*.Reports*"),
    ("pure pursuit: curvature y/d^2, not 2y/d^2", "pure_pursuit.hpp",
     "return d2 > Scalar(1e-6) ? Scalar(2) * carrot[1] / d2 : Scalar(0);",
     "return d2 > Scalar(1e-6) ? carrot[1] / d2 : Scalar(0);",
     "test_pure_pursuit", "PurePursuitGeometry/*.Curvature*"),
    ("batch: every run gets the first override set", "batch.py",
     "configs = [scenario_config(scenarios, o) for o in overrides]",
     "configs = [scenario_config(scenarios, overrides[0]) for o in overrides]",
     "python/test_batch.py", "every_run_equals_simulate"),
    ("MuJoCo loop: the controller sees the engine's true state, not the sensors'", "mujoco/loop.py",
     "measured = state if sensors is None else np.asarray(sensors.measure(k, state, change))",
     "measured = state",
     "python/test_mujoco.py", "runs_the_scenarios_sensors"),
    ("MuJoCo loop: the encoders count nothing", "mujoco/loop.py",
     "change, angles = now - angles, now", "change, angles = np.zeros(2), now",
     "python/test_mujoco.py", "runs_the_scenarios_sensors"),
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


class Result:
    """One mutant's (or one baseline's) outcome."""

    def __init__(self, status: str, detail: str = "", failed: tuple = (), build_s: float = 0.0, test_s: float = 0.0):
        self.status, self.detail, self.failed, self.build_s, self.test_s = status, detail, failed, build_s, test_s


def is_python(test: str) -> bool:
    return test.endswith(".py")


def source_of(file: str) -> Path:
    return PACKAGE / file if file.endswith(".py") else INCLUDE / "backstep" / file


def fresh_copy(src: Path, dst: Path) -> None:
    shutil.rmtree(dst, ignore_errors=True)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"), symlinks=True)


def run_cpp(index: int, file: str, mutated: str | None, test: str, gtest_filter: str, objs: list[str]) -> Result:
    """Compile tests/<test>.cpp against include/ with `file` replaced by `mutated` (None: unmutated), run it."""
    fresh_copy(INCLUDE / "backstep", OUT / "include" / "backstep")
    if mutated is not None:
        (OUT / "include" / "backstep" / file).write_text(mutated)
    exe = OUT / f"mutant{index}"
    t0 = time.monotonic()
    build = subprocess.run(CXX + [str(REPO / "tests" / f"{test}.cpp"), *objs, "-o", str(exe), "-lgtest",
                                  "-lgtest_main", "-pthread"], capture_output=True, text=True)
    build_s = time.monotonic() - t0
    if build.returncode != 0:
        return Result("??", f"does not compile\n{build.stderr[-1500:]}", build_s=build_s)
    t0 = time.monotonic()
    run = subprocess.run([str(exe), f"--gtest_filter={gtest_filter}"], capture_output=True, text=True)
    test_s = time.monotonic() - t0
    if "[==========]" not in run.stdout or re.search(r"^\[==========\] 0 tests", run.stdout, re.M):
        return Result("??", f"{test} {gtest_filter}: no test ran (rc {run.returncode})\n{run.stdout[-800:]}",
                      build_s=build_s, test_s=test_s)
    failed = tuple(sorted(set(re.findall(r"^\[  FAILED  \] ([A-Za-z_][\w/.]*)", run.stdout, re.M))))
    crashed = run.returncode != 0 and not failed
    return Result("caught" if failed or crashed else "passed", "crashed" if crashed else "", failed or
                  ((f"{test} (crashed, rc {run.returncode})",) if crashed else ()), build_s, test_s)


def installed_package() -> Path:
    out = subprocess.run([PYTHON, "-c", "import backstep, os; print(os.path.dirname(backstep.__file__))"],
                         capture_output=True, text=True, cwd="/")
    if out.returncode != 0:
        raise RuntimeError(f"{PYTHON} cannot import backstep (make python): {out.stderr.strip()[-300:]}")
    return Path(out.stdout.strip())


def run_python(file: str, mutated: str | None, test: str, k: str) -> Result:
    """pytest tests/<test> -k <k> with a copy of the installed package, `file` replaced by `mutated`, first on
    PYTHONPATH."""
    installed = installed_package()
    if not filecmp.cmp(installed / file, PACKAGE / file, shallow=False):
        return Result("??", f"the installed {installed / file} is not this checkout's (make python)")
    copy = OUT / "python"
    fresh_copy(installed, copy / "backstep")
    if mutated is not None:
        (copy / "backstep" / file).write_text(mutated)
    env = dict(os.environ, PYTHONPATH=str(copy), BACKSTEP_BUILD_DIR=str(REPO / "build"))
    seen = subprocess.run([PYTHON, "-c", "import backstep; print(backstep.__file__)"], capture_output=True,
                          text=True, env=env, cwd=str(REPO))
    if not seen.stdout.strip().startswith(str(copy)):
        return Result("??", f"the tests would import {seen.stdout.strip() or seen.stderr[-300:]}, not the copy")
    t0 = time.monotonic()
    run = subprocess.run([PYTHON, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-W", "error", "-rf",
                          str(REPO / "tests" / test), "-k", k], capture_output=True, text=True, env=env,
                         cwd=str(REPO))
    test_s = time.monotonic() - t0
    failed = tuple(sorted(set(re.findall(r"^FAILED [\w/.]+::(\w+)", run.stdout, re.M))))
    if run.returncode not in (0, 1) or (run.returncode == 1 and not failed):
        return Result("??", f"pytest {test} -k {k}: rc {run.returncode}\n{run.stdout[-1500:]}", test_s=test_s)
    return Result("caught" if failed else "passed", "", failed, 0.0, test_s)


def check(index: int, mutation: tuple, objs: list[str], baseline: dict) -> Result:
    name, file, text, replacement, test, flt = mutation
    path = source_of(file)
    original = path.read_text()
    if original.count(text) != 1:
        return Result("??", f"the text to mutate is not in {file} once (the code changed: update this script)")
    if baseline is not None:
        if (test, flt) not in baseline:
            baseline[(test, flt)] = (run_python(file, None, test, flt) if is_python(test)
                                     else run_cpp(index, file, None, test, flt, objs))
        b = baseline[(test, flt)]
        if b.status != "passed":
            return Result("??", f"unmutated, {test} {flt} does not pass: {b.status} {', '.join(b.failed)} {b.detail}")
    mutated = original.replace(text, replacement)
    if is_python(test):
        return run_python(file, mutated, test, flt)
    return run_cpp(index, file, mutated, test, flt, objs)


def table(rows: list) -> str:
    lines = ["| mutant | file | result | caught by | build s | test s |", "|---|---|---|---|---:|---:|"]
    for (name, file, *_rest), r in rows:
        caught = ", ".join(f"`{t}`" for t in r.failed) if r.failed else "—"
        name = name.replace("|", "\\|")
        result = {"caught": "caught", "passed": "**SURVIVED**"}.get(r.status, "**??**")
        build = f"{r.build_s:.0f}" if r.build_s else "—"
        lines.append(f"| {name} | `{file}` | {result} | {caught} | {build} | {r.test_s:.1f} |")
    return "\n".join(lines)


def main(args: list[str]) -> int:
    baseline = {} if "--baseline" in args else None
    only = [a for a in args if a != "--baseline"]
    OUT.mkdir(parents=True, exist_ok=True)
    selected = [(i, m) for i, m in enumerate(MUTATIONS) if not only or any(o in m[0] for o in only)]
    objs = support_objects() if any(not is_python(m[4]) for _, m in selected) else []
    rows = []
    t_start = time.monotonic()
    for i, m in selected:
        name, file, _, _, test, flt = m
        r = check(i, m, objs, baseline)
        rows.append((m, r))
        took = f"build {r.build_s:.0f} s, tests {r.test_s:.1f} s"
        if r.status == "caught":
            print(f"caught   {name} ({file}): {', '.join(r.failed)} ({took})")
        elif r.status == "passed":
            print(f"SURVIVED {name} ({file}): {test} {flt} passed ({took})")
        else:
            print(f"??       {name} ({file}): {r.detail}")
        sys.stdout.flush()
    shutil.rmtree(OUT / "include", ignore_errors=True)
    shutil.rmtree(OUT / "python", ignore_errors=True)
    print(f"\n{len(rows)} mutants in {time.monotonic() - t_start:.0f} s\n")
    print(table(rows))
    return 0 if all(r.status == "caught" for _, r in rows) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
