#!/usr/bin/env python3
"""Writes config/benchmark/: the paths beyond the paper's four on which the
adaptive controllers must generalise (issue 17).

    tools/make-benchmark-paths.py [OUT_DIR]      (default config/benchmark)

Families (each a scenario file; the waypoint ones with a CSV of timed
points sampled from the analytic curve every 0.2 s and interpolated by the
C1 cubic spline):

- figure-eight: Gerono's lemniscate x = a sin(s), y = a sin(s) cos(s), of
  half-width 1 m and 2.5 m, at about 0.5 m/s;
- circle: radius 0.5 m (counter-clockwise), 1 m (clockwise), 3 m
  (clockwise), 0.5 m/s;
- s-curve: the sinusoid y = A sin(w x / u) at u = 1.0 m/s, and two lane
  changes (a 1 m lateral shift over 3 m of travel) at 0.3 and 1.2 m/s;
- stop: straight lines with trapezoidal speed profiles that stop and go on
  (0.8 m/s at 0.5 m/s^2 with one stop; 0.4 m/s at 0.3 m/s^2 with two),
  interpolated linearly: a cubic spline through the held points would
  overshoot each stop and reverse;
- random: three smooth random splines (seeds 1, 2, 3) through points a
  random walk of 1-2 m steps places, at 0.3-0.8 m/s.

Every robot starts off its path (0.3 m to the side, 0.3 rad of heading)
so that the gains matter. The design set is {circle, s-curve}; the held-out
set {figure-eight, stop, random} (the `family` and `held_out` comment lines
of each file say which). Deterministic: the same output on every run.
"""

from __future__ import annotations

import math
import os
import random
import sys
from typing import Callable, List, Sequence, Tuple

HERE = os.path.dirname(os.path.abspath(__file__))
SAMPLE = 0.2  # [s] between waypoints

COMMON = """robot: ../robot.yaml              # the controller's nominal model (path relative to this file)

simulation:
  control_period: 0.01            # T [s]
  substeps: 10                    # RK4 steps of the plant per control period

controller:
  type: fixed
  gains:
    k_x: 1.0                      # K_x [1/s]
    k_y: 55.0                     # K_y [1/m^2], the paper's
    k_theta: 15.0                 # K_theta [1/m]
"""

HELD_OUT = {"figure-eight", "stop", "random"}


def header(name: str, family: str, what: str, duration: float, pose: Sequence[float]) -> str:
    return (f"# {what}\n"
            f"# family: {family}\n"
            f"# held_out: {'true' if family in HELD_OUT else 'false'}\n"
            f"# Written by tools/make-benchmark-paths.py; keys: config/README.md.\n"
            f"name: {name}\n"
            f"duration: {duration:.1f}                    # [s]\n"
            f"initial_pose: [{pose[0]:.4f}, {pose[1]:.4f}, {pose[2]:.4f}]  # [x m, y m, theta rad]\n"
            f"initial_velocity: [0.0, 0.0]\n\n")


def offset_pose(x: float, y: float, heading: float) -> Tuple[float, float, float]:
    """0.3 m to the left of (x, y) along `heading`, turned 0.3 rad away."""
    return (x - 0.3 * math.sin(heading), y + 0.3 * math.cos(heading), heading - 0.3)


def arc_length_time(curve: Callable[[float], Tuple[float, float]], s_end: float, speed: Callable[[float], float],
                    duration: float) -> List[Tuple[float, float, float]]:
    """Timed points of `curve` (a function of its parameter s in [0, s_end])
    traversed at speed(t), sampled every SAMPLE seconds."""
    # Arc length as a function of s, tabulated finely.
    n = 20000
    table = [(0.0, 0.0)]
    px, py = curve(0.0)
    length = 0.0
    for i in range(1, n + 1):
        s = s_end * i / n
        x, y = curve(s)
        length += math.hypot(x - px, y - py)
        table.append((s, length))
        px, py = x, y
    points = []
    t, travelled, j = 0.0, 0.0, 0
    steps = int(round(duration / SAMPLE))
    dt = SAMPLE / 50
    for k in range(steps + 1):
        t_k = k * SAMPLE
        while t < t_k - 1e-12:
            travelled += speed(t) * dt
            t += dt
        target = min(travelled, length)
        while j < n and table[j + 1][1] < target:
            j += 1
        s0, l0 = table[j]
        s1, l1 = table[min(j + 1, n)]
        s = s0 if l1 == l0 else s0 + (s1 - s0) * (target - l0) / (l1 - l0)
        x, y = curve(s)
        points.append((t_k, x, y))
    return points


def waypoint_file(out: str, name: str, family: str, what: str, points: List[Tuple[float, float, float]],
                  interpolation: str = "cubic") -> None:
    (t0, x0, y0), (_, x1, y1) = points[0], points[1]
    heading = math.atan2(y1 - y0, x1 - x0)
    with open(os.path.join(out, name + ".csv"), "w", encoding="utf-8") as f:
        f.write("t,x,y\n")
        for t, x, y in points:
            f.write(f"{t:.3f},{x:.6f},{y:.6f}\n")
    with open(os.path.join(out, name + ".yaml"), "w", encoding="utf-8") as f:
        f.write(header(name, family, what, points[-1][0], offset_pose(x0, y0, heading)))
        f.write("trajectory:\n  type: waypoints\n"
                f"  csv: {name}.csv                  # [t s, x m, y m] every {SAMPLE} s\n"
                f"  interpolation: {interpolation}\n\n")
        f.write(COMMON)


def circle_file(out: str, name: str, radius: float, direction: int, duration: float) -> None:
    start_angle = -math.pi / 2
    x0, y0 = radius * math.cos(start_angle), radius * math.sin(start_angle)
    heading = start_angle + direction * math.pi / 2
    sense = "counter-clockwise" if direction > 0 else "clockwise"
    with open(os.path.join(out, name + ".yaml"), "w", encoding="utf-8") as f:
        f.write(header(name, "circle", f"A circle of radius {radius} m, {sense}, at 0.5 m/s.", duration,
                       offset_pose(x0, y0, heading)))
        f.write("trajectory:\n  type: circular\n  centre: [0.0, 0.0]\n"
                f"  radius: {radius}\n  speed: 0.5\n  start_angle: {start_angle!r}\n  direction: {direction}\n\n")
        f.write(COMMON)


def sinusoid_file(out: str, name: str, u: float, amplitude: float, w: float, duration: float) -> None:
    heading = math.atan2(amplitude * w, u)
    with open(os.path.join(out, name + ".yaml"), "w", encoding="utf-8") as f:
        f.write(header(name, "s-curve", f"S-curves: y = {amplitude} sin({w} t) at {u} m/s forward.", duration,
                       offset_pose(0.0, 0.0, heading)))
        f.write("trajectory:\n  type: sinusoidal\n"
                f"  forward_speed: {u}\n  amplitude: {amplitude}\n  angular_frequency: {w}\n  start: [0.0, 0.0]\n\n")
        f.write(COMMON)


def trapezoid(v_max: float, accel: float, length: float) -> Callable[[float], float]:
    """Speed of a rest-to-rest trapezoidal profile over `length`."""
    t_ramp = v_max / accel
    if accel * t_ramp * t_ramp > length:  # triangular
        t_ramp = math.sqrt(length / accel)
        v_max = accel * t_ramp
    t_cruise = (length - accel * t_ramp * t_ramp) / v_max
    total = 2 * t_ramp + t_cruise

    def v(t: float) -> float:
        if t <= 0 or t >= total:
            return 0.0
        if t < t_ramp:
            return accel * t
        if t < t_ramp + t_cruise:
            return v_max
        return accel * (total - t)

    v.total = total  # type: ignore[attr-defined]
    return v


def main(out: str) -> int:
    os.makedirs(out, exist_ok=True)
    # Figure-eights.
    for name, a in (("figure_eight_small", 1.0), ("figure_eight_large", 2.5)):
        curve = lambda s, a=a: (a * math.sin(s), a * math.sin(s) * math.cos(s))
        length = sum(math.hypot(*(q - p for p, q in zip(curve(2 * math.pi * i / 4000), curve(2 * math.pi * (i + 1) / 4000))))
                     for i in range(4000))
        pts = arc_length_time(curve, 4 * math.pi, lambda t: 0.5, math.floor(2 * length / 0.5 / SAMPLE) * SAMPLE)
        waypoint_file(out, name, "figure-eight", f"Gerono's lemniscate of half-width {a} m at 0.5 m/s, twice round.", pts)
    # Circles.
    circle_file(out, "circle_r0_5_ccw", 0.5, 1, 25.0)
    circle_file(out, "circle_r1_cw", 1.0, -1, 25.0)
    circle_file(out, "circle_r3_cw", 3.0, -1, 40.0)
    # S-curves and lane changes.
    sinusoid_file(out, "s_curve_1mps", 1.0, 0.5, 1.0, 20.0)
    for name, v in (("lane_change_0_3mps", 0.3), ("lane_change_1_2mps", 1.2)):
        curve = lambda s: (s, 0.5 * (1 + math.tanh(2.0 * (s - 4.0) / 1.5)))
        length = 10.0
        duration = length / v
        pts = arc_length_time(curve, length, lambda t, v=v: v, duration)
        waypoint_file(out, name, "s-curve", f"A 1 m lane change over about 3 m of travel at {v} m/s.", pts)
    # Speed profiles with stops.
    first, second = trapezoid(0.8, 0.5, 4.0), trapezoid(0.8, 0.5, 4.0)
    hold = 2.0

    def line_speed(t: float) -> float:
        if t < first.total:  # type: ignore[attr-defined]
            return first(t)
        return second(t - first.total - hold)  # type: ignore[attr-defined]

    total = first.total + hold + second.total + 2.0  # type: ignore[attr-defined]
    pts = arc_length_time(lambda s: (s, 0.0), 8.0, line_speed, total)
    waypoint_file(out, "stop_and_go_line", "stop",
                  "A straight line, 0.8 m/s at 0.5 m/s^2: 4 m, a 2 s stop, 4 m more, then rest.", pts, "linear")
    slow = trapezoid(0.4, 0.3, 1.5)
    total = 3 * (slow.total + 1.5) + 1.0  # type: ignore[attr-defined]
    period = slow.total + 1.5  # type: ignore[attr-defined]
    pts = arc_length_time(lambda s: (s * math.cos(0.5), s * math.sin(0.5)), 4.5, lambda t: slow(t % period), total)
    waypoint_file(out, "stop_and_go_slow", "stop",
                  "A straight line at 0.5 rad, three 1.5 m legs at 0.4 m/s and 0.3 m/s^2, 1.5 s stops between.",
                  pts, "linear")
    # Random smooth splines.
    for seed in (1, 2, 3):
        rng = random.Random(seed)
        x, y, heading = 0.0, 0.0, 0.0
        t = 0.0
        rows = [(t, x, y)]
        for _ in range(12):
            heading += rng.uniform(-1.0, 1.0)
            step = rng.uniform(1.0, 2.0)
            x, y = x + step * math.cos(heading), y + step * math.sin(heading)
            t += step / rng.uniform(0.3, 0.8)
            rows.append((t, x, y))
        with open(os.path.join(out, f"random_spline_{seed}.csv"), "w", encoding="utf-8") as f:
            f.write("t,x,y\n")
            for r in rows:
                f.write(f"{r[0]:.3f},{r[1]:.6f},{r[2]:.6f}\n")
        x1, y1 = rows[1][1], rows[1][2]
        with open(os.path.join(out, f"random_spline_{seed}.yaml"), "w", encoding="utf-8") as f:
            f.write(header(f"random_spline_{seed}", "random",
                           f"A smooth random spline (seed {seed}): 12 steps of a random walk, 0.3-0.8 m/s.",
                           rows[-1][0], offset_pose(0.0, 0.0, math.atan2(y1, x1))))
            f.write("trajectory:\n  type: waypoints\n"
                    f"  csv: random_spline_{seed}.csv\n  interpolation: cubic\n\n")
            f.write(COMMON)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "config", "benchmark")))
