"""The real bases of config/robots/ (issue 29): each file's numbers are physical and cited, the
generated scenario files are up to date, and each robot's closed loop converges on the plant and
on MuJoCo (its model generated from the same file)."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import backstep
from conftest import REPO, optional

ROBOTS = ("turtlebot3_burger", "turtlebot3_waffle_pi", "clearpath_jackal", "clearpath_husky")
NUMBER_LINE = re.compile(r"^\s+(\w+):\s*(-?[0-9.][0-9.e+-]*)\s*(#.*)?$")


def _path(robot: str) -> Path:
    return REPO / "config" / "robots" / f"{robot}.yaml"


@pytest.mark.parametrize("robot", ROBOTS)
def test_numbers_are_physical(robot: str) -> None:
    cfg = backstep.load_scenario(_path(robot))
    r = cfg.robot
    for name in ("chassis_mass", "chassis_inertia", "wheel_mass", "wheel_spin_inertia", "wheel_diameter_inertia",
                 "wheel_radius", "half_track", "friction_coefficient"):
        assert math.isfinite(getattr(r, name)) and getattr(r, name) > 0, name
    assert r.wheel_spin_inertia <= 2 * r.wheel_diameter_inertia  # a rigid wheel
    assert r.wheel_spin_inertia <= r.wheel_mass * r.wheel_radius ** 2
    assert 0.01 < r.wheel_radius < 0.5 and 0.05 < r.half_track < 1.0 and 0.5 < r.chassis_mass < 200
    assert abs(r.com_offset) < r.half_track and -r.wheel_radius < r.com_height < 0.5
    lim = cfg.controller.backstepping.limits
    for name in ("v_max", "omega_max", "accel_max", "alpha_max"):
        assert math.isfinite(getattr(lim, name)) and getattr(lim, name) > 0, name
    assert cfg.trajectory.speed <= lim.v_max / 2 + 1e-12  # the scenarios run at half the top speed
    act, pd = cfg.plant.actuator, cfg.controller.backstepping.wheel_pd
    assert math.isfinite(act.stall_torque) and math.isfinite(act.no_load_speed)
    assert float(np.max(pd.torque_max)) <= act.stall_torque
    # the top speed is what the motors can turn the wheels at (within the supply's 10 %)
    assert lim.v_max <= 1.1 * act.no_load_speed * r.wheel_radius
    # the torque limit is within the traction limit mu (m g / 2) R of a wheel
    m = r.chassis_mass + 2 * r.wheel_mass
    assert float(np.max(pd.torque_max)) <= r.friction_coefficient * m * 9.81 / 2 * r.wheel_radius * 1.001


@pytest.mark.parametrize("robot", ROBOTS)
def test_every_number_is_cited(robot: str) -> None:
    """Each number of the robot file has a comment beside it (its source, or how it was estimated),
    and the sources the comments cite are named in the file's header."""
    lines = _path(robot).read_text().splitlines()
    uncited = [line for line in lines if NUMBER_LINE.match(line) and not NUMBER_LINE.match(line).group(3)
               and NUMBER_LINE.match(line).group(1) not in ("k_x", "control_period", "substeps")]
    assert not uncited, uncited
    tags = set(re.findall(r"\[([a-z][a-z0-9]{3,})\]", "\n".join(line for line in lines if not line.startswith("#"))))
    header = "\n".join(line for line in lines if line.startswith("#"))
    for tag in tags:
        assert re.search(rf"#\s+\[{tag}\]", header), f"[{tag}] is cited but not named in the header"
    assert "estimate" in _path(robot).read_text()


def test_generated_scenarios_are_up_to_date() -> None:
    r = subprocess.run([sys.executable, str(REPO / "tools" / "robots-table.py"), "check"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    for robot in ROBOTS:
        for scenario in ("linear", "sinusoidal", "rectangular", "circular"):
            cfg = backstep.load_scenario(REPO / "config" / "robots" / robot / f"{scenario}.yaml")
            assert cfg.controller.backstepping.limits.v_max == backstep.load_scenario(_path(robot)).controller.\
                backstepping.limits.v_max


def _converged(r, scale: float) -> None:
    e = np.hypot(r.log["e_x"], r.log["e_y"])
    tail = e[-200:]  # the last 2 s
    assert r.faults == 0
    assert r.metrics["reach_time_s"] is not None, r.metrics
    assert float(tail.max()) < 0.02 * scale, float(tail.max())


@pytest.mark.parametrize("robot", ROBOTS)
def test_closed_loop_converges_on_the_plant(robot: str) -> None:
    cfg = backstep.load_scenario(_path(robot))
    r = backstep.simulate(_path(robot), "fixed", {"duration": 12.0})
    _converged(r, cfg.trajectory.speed / 0.5)


@pytest.mark.parametrize("robot", ROBOTS)
def test_closed_loop_converges_on_mujoco(robot: str) -> None:
    optional("mujoco", "mujoco")
    from backstep.mujoco import simulate

    cfg = backstep.load_scenario(_path(robot))
    r = simulate(_path(robot), "fixed", {"duration": 12.0})
    _converged(r, cfg.trajectory.speed / 0.5)
    assert float(np.max(np.abs(r.log["pitch"]))) < 0.3  # on its wheels and its caster
