"""backstep.mujoco against the real MuJoCo: the generated model agrees with the planar plant,
the loop gives the core's result object, bad models and keys give one clear error.
Short runs only (the whole file takes a few seconds)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import backstep  # noqa: E402
from backstep import mujoco as bm  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "config" / "scenarios"
ROBOTS = ROOT / "config" / "robots"


def _torque(t):
    return (0.9 * math.sin(2 * math.pi * 0.5 * t) + 0.25, 0.9 * math.sin(2 * math.pi * 0.3 * t + 0.5) + 0.25)


@pytest.mark.parametrize("scenario", ["circular", "circular_mismatch"])
def test_open_loop_agrees_with_the_plant_and_converges_with_the_timestep(scenario):
    # circular_mismatch: wheel friction (joint damping) and a torque disturbance on both sides.
    path = SCENARIOS / f"{scenario}.yaml"
    coarse = bm.open_loop(path, _torque, timestep=2e-4, overrides={"duration": 1.5})
    fine = bm.open_loop(path, _torque, timestep=1e-4, overrides={"duration": 1.5})
    assert np.max(np.abs(fine.plant[:, 3])) > 0.2 and np.max(np.abs(fine.plant[:, 4])) > 0.5  # it really moves
    assert fine.v_error < 1e-3 and fine.omega_error < 1e-3, (fine.v_error, fine.omega_error)
    # First-order engine: half the step, about half the difference (a model error would not fall).
    assert fine.v_error < 0.7 * coarse.v_error and fine.omega_error < 0.7 * coarse.omega_error
    # The pose follows too.
    assert np.max(np.hypot(fine.engine[:, 0] - fine.plant[:, 0], fine.engine[:, 1] - fine.plant[:, 1])) < 1e-3


def test_normal_forces_at_rest_are_the_moment_balance():
    robot = backstep.RobotParams()
    payload, offset = 3.0, (0.12, 0.1, 0.2)
    engine = bm.EngineRobot.from_xml(bm.generate_mjcf(robot, payload_mass=payload, payload_offset=offset))
    engine.reset()
    engine.state()
    e = engine.extras()
    expected = bm.static_normal_forces(robot, None, payload, offset)
    assert np.allclose(e[4:7], expected, rtol=2e-3), (e[4:7], expected)
    assert abs(e[2]) < 1e-4 and abs(e[3]) < 1e-4  # level at rest


def test_closed_loop_is_backstep_simulate_on_the_engine(tmp_path):
    over = {"duration": 6.0}
    r = bm.simulate(SCENARIOS / "circular.yaml", "fixed", over)
    plant = backstep.simulate(SCENARIOS / "circular.yaml", "fixed", over)
    assert type(r) is type(plant) and r.engine.startswith("mujoco") and plant.engine == ""
    assert r.log.rows == plant.log.rows
    iae, iae_p = r.metrics["position_iae_m_s"], plant.metrics["position_iae_m_s"]
    assert abs(iae - iae_p) / iae_p < 0.02, (iae, iae_p)
    assert set(r.metrics) == set(plant.metrics)
    # The metrics are the core's, of this log: recompute with the bound accumulator.
    acc = backstep.MetricsAccumulator(0.01, 6.0)
    for k in range(r.log.rows):
        L = {c: r.log[c][k] for c in ("t", "e_x", "e_y", "e_theta", "v", "omega", "omega_c", "tau_r", "tau_l")}
        acc.add(L["t"], [L["e_x"], L["e_y"], L["e_theta"]], [L["v"], L["omega"]], L["omega_c"],
                [L["tau_r"], L["tau_l"]], bool(int(r.log["status"][k]) & int(backstep.Status.torque_saturated)))
    assert acc.result().position_iae == pytest.approx(iae, rel=1e-12)
    for col in bm.EXTRA_COLUMNS:
        assert col in r.log and col in r.units
    assert np.nanmax(r.log["slip_r"]) < 0.05  # μ = 1 holds a 0.5 m/s circle
    r.write_log_csv(tmp_path / "log.csv")
    header = (tmp_path / "log.csv").read_text().splitlines()[0].split(",")
    assert header == list(backstep.log_column_names) + list(bm.EXTRA_COLUMNS)
    data = np.loadtxt(tmp_path / "log.csv", delimiter=",", skiprows=1)
    assert np.array_equal(data[:, :len(backstep.log_column_names)], r.log.array)
    r.write_metrics_json(tmp_path / "metrics.json")
    assert json.loads((tmp_path / "metrics.json").read_text())["metrics"]["position_iae_m_s"] == iae


def _max_slip(r):
    return float(np.nanmax(np.concatenate([r.log["slip_r"], r.log["slip_l"]])))


def test_physical_limits_keep_the_chassis_on_its_caster():
    # computed-torque's first push passes m_c g d: the caster leaves the floor and the chassis pitches nose
    # up (pitch < 0). controller.limits.physical keeps the summed torque below that: the chassis stays as
    # level as it is at rest (contact penetration, < 1e-4 rad), and the engine still agrees with the plant.
    path = SCENARIOS / "circular.yaml"
    limits = {"duration": 1.5, "controller.limits.physical": True, "robot.friction_coefficient": 1.0}
    free = bm.simulate(path, "computed-torque", {"duration": 1.5})
    held = bm.simulate(path, "computed-torque", limits)
    assert -free.log["pitch"].min() > math.radians(1.0)
    assert np.abs(held.log["pitch"]).max() < 2e-4
    assert any(int(s) & int(backstep.Status.traction_limited) for s in held.log["status"])
    assert _max_slip(held) < 0.05 < _max_slip(free)
    iae, iae_p = held.metrics["position_iae_m_s"], backstep.simulate(path, "computed-torque", limits).metrics[
        "position_iae_m_s"]
    assert abs(iae - iae_p) / iae_p < 0.02, (iae, iae_p)


def test_physical_limits_turn_the_rectangle_corners_without_skidding():
    # At the rectangle's corners the controllers ask one wheel for ~10 N m where the floor carries
    # mu N R / 2 per wheel: the wheel skids and the engine run ends on its back. The physical limits bound
    # each wheel's torque to its share of the traction (traction_limits.hpp), not only the summed torque:
    # the corners then turn on the engine as on the plant.
    path = SCENARIOS / "rectangular.yaml"
    short = {"duration": 17.0}  # past the first corners, where every unlimited run diverged by 16.4 s
    with pytest.raises(RuntimeError, match="diverged"):
        bm.simulate(path, "fixed", short)
    limits = {**short, "controller.limits.physical": True, "robot.friction_coefficient": 1.0}
    held = bm.simulate(path, "fixed", limits)
    assert held.faults == 0 and _max_slip(held) < 0.05
    iae, iae_p = held.metrics["position_iae_m_s"], backstep.simulate(path, "fixed", limits).metrics["position_iae_m_s"]
    assert abs(iae - iae_p) / iae_p < 0.02, (iae, iae_p)


def test_the_nmpc_plans_against_the_engine_as_on_the_plant():
    # The NMPC plans in Python every period (backstep.nmpc): the engine loop asks its planner with the
    # engine's state, as backstep.simulate does with the plant's; the two runs agree.
    path = SCENARIOS / "circular.yaml"
    short = {"duration": 3.0}
    engine = bm.simulate(path, "nmpc", short)
    plant = backstep.simulate(path, "nmpc", short)
    assert engine.solver["solves"] == plant.solver["solves"] > 0 and engine.solver["failures"] == 0
    assert np.abs(engine.log["tau_r"]).max() > 0.5  # it drives, not a zero command
    iae, iae_p = engine.metrics["position_iae_m_s"], plant.metrics["position_iae_m_s"]
    assert abs(iae - iae_p) / iae_p < 0.02, (iae, iae_p)


def test_a_slippery_floor_holds_with_the_wheel_torque_below_its_traction():
    # mu = 0.3: the start's torques skid the wheels (the planar model's no-slip is untrue), but with each
    # wheel's torque below its traction mu N R the robot still reaches the circle.
    path = SCENARIOS / "circular.yaml"
    mu = 0.3
    robot = backstep.load_scenario(path).plant.robot
    n_r, n_l, _ = bm.static_normal_forces(robot, None, 0.0, [0.0, 0.0, 0.0])
    limit = 0.75 * mu * min(n_r, n_l) * robot.wheel_radius
    r = bm.simulate(path, "fixed", {"duration": 8.0, "mujoco.floor_friction": mu,
                                    "controller.wheel_pd.torque_max": limit})
    e = np.hypot(r.log["e_x"], r.log["e_y"])
    assert _max_slip(r) > 0.1  # it does slip
    assert e[-100:].max() < 0.05 < e[:50].max() and r.faults == 0


def test_sensors_and_motor_dynamics_are_refused_not_ignored():
    path = SCENARIOS / "circular.yaml"
    with pytest.raises(ValueError, match=r"sensors\.\*: backstep\.mujoco gives the controller the engine's true"):
        bm.simulate(path, "fixed", {"duration": 0.1, "sensors.delay": 0.01})
    with pytest.raises(ValueError, match=r"plant\.actuator\.\*"):
        bm.simulate(path, "fixed", {"duration": 0.1, "plant.actuator.time_constant": 0.01})


def test_wheel_inertia_that_no_rigid_body_has_is_an_error():
    robot = backstep.RobotParams()
    robot.wheel_diameter_inertia = robot.wheel_spin_inertia / 2 * (1 - 4e-7)  # the core's tolerance admits it
    robot.validate()
    with pytest.raises(bm.ModelError, match=r"wheel_spin_inertia.*I_m \+ I_m >= I_w"):
        bm.generate_mjcf(robot)


def test_a_hand_written_robot_runs_through_the_same_loop():
    model = ROBOTS / "small_wheels.xml"
    names = dict(right_wheel="drive_R", left_wheel="drive_L", base="base_link")
    engine = bm.EngineRobot.from_file(model, **names)
    assert engine.half_track == pytest.approx(0.19)
    assert (engine.right.sign, engine.left.sign) == (-1.0, 1.0)  # its right axis points outwards
    assert engine.right.torque_per_ctrl == 2.0
    r = bm.simulate(ROBOTS / "small_wheels.yaml", "fixed", {"duration": 8.0}, model=model, **names)
    e = np.hypot(r.log["e_x"], r.log["e_y"])
    assert e[-100:].max() < 0.05 < e[:50].max()  # starts off the circle, is on it at the end
    assert r.faults == 0


def test_a_missing_joint_name_is_one_clear_error():
    with pytest.raises(bm.ModelError) as e:
        bm.EngineRobot.from_file(ROBOTS / "small_wheels.xml", right_wheel="right_wheel", left_wheel="drive_L",
                                 base="base_link")
    msg = str(e.value)
    assert "small_wheels.xml" in msg and "'right_wheel'" in msg and "wheel_R_joint" in msg and "drive_R" in msg
    with pytest.raises(bm.ModelError, match="base body 'chassis'.*base_link"):
        bm.EngineRobot.from_file(ROBOTS / "small_wheels.xml", right_wheel="drive_R", left_wheel="drive_L")


def test_mujoco_keys_are_validated_by_the_loader():
    cfg = backstep.load_scenario(SCENARIOS / "circular.yaml", {"mujoco.floor_friction": 0.3, "mujoco.timestep": 0.002,
                                                               "mujoco.payload.mass": 2,
                                                               "mujoco.payload.offset": [0.1, 0, 0.2]})
    assert (cfg.mujoco.floor_friction, cfg.mujoco.timestep, cfg.mujoco.payload_mass) == (0.3, 0.002, 2.0)
    assert list(cfg.mujoco.payload_offset) == [0.1, 0.0, 0.2]
    assert backstep.ScenarioConfig().mujoco.engine_timestep(0.0025) == pytest.approx(0.0025 / 3)
    with pytest.raises(backstep.ConfigError, match=r"mujoco\.timestep = 0\.003: expected a divisor"):
        backstep.load_scenario(SCENARIOS / "circular.yaml", {"mujoco.timestep": 0.003})
    with pytest.raises(backstep.ConfigError, match=r"mujoco\.payload\.mass = -1"):
        backstep.load_scenario(SCENARIOS / "circular.yaml", {"mujoco.payload.mass": -1})
    with pytest.raises(backstep.ConfigError, match=r"mujoco\.floor_friction = 0"):
        backstep.load_scenario(SCENARIOS / "circular.yaml", {"mujoco.floor_friction": 0})


def test_command_line(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "backstep", "mujoco", str(SCENARIOS / "linear.yaml"), "--controller",
                        "fixed", "--set", "duration=2", "--out", str(out)], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert p.returncode == 0, p.stderr
    for f in ("log.csv", "metrics.json", "fig_overlay.png", "fig_engine.png"):
        assert (out / f).is_file(), f
    assert "planar plant" in p.stdout
    bad = subprocess.run([sys.executable, "-m", "backstep", "mujoco", str(ROBOTS / "small_wheels.yaml"), "--model",
                          str(ROBOTS / "small_wheels.xml"), "--out", str(out)], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert bad.returncode == 2
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("backstep: error: ") and "right wheel 'right_wheel'" in lines[0]


def test_demo_report_has_the_engine_section(tmp_path):
    # `make demo`'s path: a comparison config with mujoco: true runs every run again on the engine and
    # report.md gets the section, its table and an overlay figure per scenario.
    from backstep.cli import main

    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(f"title: tiny\nscenarios: [{SCENARIOS / 'linear.yaml'}]\ncontrollers: [fixed]\n"
                   "gain_sets:\n  paper: {}\noverrides: {duration: 2.0}\nmujoco: true\n")
    out = tmp_path / "out"
    assert main(["compare", str(cfg), "--out", str(out), "--jobs", "1"]) == 0
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## The same runs on MuJoCo" in report and "1 of 1 runs are within 2 %" in report
    png = out / "mujoco" / "overlay_linear.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "mujoco/overlay_linear.png" in report
    run, = json.loads((out / "summary.json").read_text())["mujoco"]["runs"]
    assert run["status"] == "ok" and abs(run["relative"]) < 0.02


def test_payload_on_a_hand_written_robot_is_carried_by_its_supports():
    # mujoco.payload on a loaded MJCF: a point mass on its base body, so the supports carry its weight.
    model = ROBOTS / "small_wheels.xml"
    names = dict(right_wheel="drive_R", left_wheel="drive_L", base="base_link")
    loads = []
    for mass in (0.0, 3.0):
        cfg = backstep.load_scenario(ROBOTS / "small_wheels.yaml", {"mujoco.payload.mass": mass,
                                                                    "mujoco.payload.offset": [0.05, 0.1, 0.1]})
        robot = bm.make_robot(cfg, model, **names)
        robot.reset()
        robot.state()
        for _ in range(200):  # settle on the floor
            robot.apply_torque(np.zeros(2))
            robot.step()
        robot.state()
        loads.append(robot.extras()[4:7])
    added = np.sum(loads[1]) - np.sum(loads[0])
    assert added == pytest.approx(3.0 * 9.81, rel=5e-3), (loads, added)
    assert loads[1][1] - loads[0][1] > loads[1][0] - loads[0][0]  # to the left: the left wheel takes more
