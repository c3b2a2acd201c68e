"""backstep.mujoco against the real MuJoCo: the generated model agrees with the planar plant,
the loop gives the core's result object, bad models and keys give one clear error.
Short runs only (the whole file takes a few seconds). Every engine run's log is checked finite
(`_finite`): a NaN or Inf never reaches a log or a metric, whatever the MuJoCo version.
Under `make test` (BACKSTEP_TEST_STRICT=1) a missing MuJoCo fails the file instead of skipping it."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import optional

mujoco = optional("mujoco", "mujoco")

import backstep  # noqa: E402
from backstep import mujoco as bm  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "config" / "scenarios"
ROBOTS = ROOT / "config" / "robots"


def _finite(r):
    """r (a SimulationResult or an EngineError's rows) with every log value and metric finite."""
    columns = r if isinstance(r, dict) else {c: r.log[c] for c in r.log}
    bad = [c for c, v in columns.items() if not np.all(np.isfinite(v))]
    assert not bad, f"non-finite values in {bad}"
    if not isinstance(r, dict):
        # (reach time is NaN by definition when the error never settles: not an engine value)
        assert all(math.isfinite(v) for k, v in r.metrics.items() if isinstance(v, float) and "reach" not in k), \
            r.metrics
    return r


def _torque(t):
    return (0.9 * math.sin(2 * math.pi * 0.5 * t) + 0.25, 0.9 * math.sin(2 * math.pi * 0.3 * t + 0.5) + 0.25)


@pytest.mark.parametrize("scenario", ["circular", "circular_mismatch"])
def test_open_loop_agrees_with_the_plant_and_converges_with_the_timestep(scenario):
    # circular_mismatch: wheel friction (joint damping) and a torque disturbance on both sides.
    path = SCENARIOS / f"{scenario}.yaml"
    coarse = bm.open_loop(path, _torque, timestep=2e-4, overrides={"duration": 1.5})
    fine = bm.open_loop(path, _torque, timestep=1e-4, overrides={"duration": 1.5})
    assert np.all(np.isfinite(fine.engine)) and np.all(np.isfinite(coarse.engine))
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
    r = _finite(bm.simulate(SCENARIOS / "circular.yaml", "fixed", over))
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
    assert np.max(r.log["slip_r"]) < 0.05  # μ = 1 holds a 0.5 m/s circle
    r.write_log_csv(tmp_path / "log.csv")
    header = (tmp_path / "log.csv").read_text().splitlines()[0].split(",")
    assert header == list(backstep.log_column_names) + list(bm.EXTRA_COLUMNS)
    data = np.loadtxt(tmp_path / "log.csv", delimiter=",", skiprows=1)
    assert np.array_equal(data[:, :len(backstep.log_column_names)], r.log.array)
    r.write_metrics_json(tmp_path / "metrics.json")
    assert json.loads((tmp_path / "metrics.json").read_text())["metrics"]["position_iae_m_s"] == iae


def _max_slip(r):
    log = r if isinstance(r, dict) else r.log
    return float(np.max(np.concatenate([log["slip_r"], log["slip_l"]])))


def test_physical_limits_keep_the_chassis_on_its_caster():
    # computed-torque's first push passes m_c g d: the caster leaves the floor and the chassis pitches nose
    # up (pitch < 0). controller.limits.physical keeps the summed torque below that: the chassis stays as
    # level as it is at rest (contact penetration, < 1e-4 rad), and the engine still agrees with the plant.
    path = SCENARIOS / "circular.yaml"
    limits = {"duration": 1.5, "controller.limits.physical": True, "robot.friction_coefficient": 1.0}
    free = _finite(bm.simulate(path, "computed-torque", {"duration": 1.5}))
    held = _finite(bm.simulate(path, "computed-torque", limits))
    assert -free.log["pitch"].min() > math.radians(1.0)
    assert np.abs(held.log["pitch"]).max() < 2e-4
    assert any(int(s) & int(backstep.Status.traction_limited) for s in held.log["status"])
    assert _max_slip(held) < 0.05 < _max_slip(free)
    iae, iae_p = held.metrics["position_iae_m_s"], backstep.simulate(path, "computed-torque", limits).metrics[
        "position_iae_m_s"]
    assert abs(iae - iae_p) / iae_p < 0.02, (iae, iae_p)


def test_physical_limits_turn_the_rectangle_corners_without_skidding():
    # At the rectangle's corners the controllers ask one wheel for ~10 N m where the floor carries
    # mu N R / 2 per wheel: the wheel skids and the robot ends on its back. What ends the engine run then
    # depends on the engine's version (MuJoCo 4.0 blows up numerically, 4.2 tumbles the robot to a pitch of
    # 90 degrees): the test asserts the physical events, from the log up to the end: the wheels skid (a slip
    # speed no rolling wheel has) and the run ends with the robot off its wheels or the engine lost, never
    # with a NaN in the log. The physical limits bound each wheel's torque to its share of the traction
    # (traction_limits.hpp), not only the summed torque: the corners then turn on the engine as on the plant.
    path = SCENARIOS / "rectangular.yaml"
    short = {"duration": 17.0}  # past the first corners, where every unlimited run ended by 16.4 s
    with pytest.raises(bm.EngineError) as ended:
        bm.simulate(path, "fixed", short)
    err = ended.value
    assert err.cause in ("tumbled", "diverged", "non-finite", "airborne"), err.cause
    assert 5.0 < err.t <= 17.0 and str(err).count("\n") == 0  # after the first corner, one line
    skidded = _finite(err.rows)
    assert len(skidded["t"]) == round(err.t / backstep.load_scenario(path).control_period)  # every row before t
    assert _max_slip(skidded) > 0.5  # m/s: the skid the limits prevent (below 0.05 with them, below)
    limits = {**short, "controller.limits.physical": True, "robot.friction_coefficient": 1.0}
    held = _finite(bm.simulate(path, "fixed", limits))
    assert held.faults == 0 and _max_slip(held) < 0.05
    iae, iae_p = held.metrics["position_iae_m_s"], backstep.simulate(path, "fixed", limits).metrics["position_iae_m_s"]
    assert abs(iae - iae_p) / iae_p < 0.02, (iae, iae_p)


def test_the_nmpc_plans_against_the_engine_as_on_the_plant():
    # The NMPC plans in Python every period (backstep.nmpc): the engine loop asks its planner with the
    # engine's state, as backstep.simulate does with the plant's; the two runs agree.
    path = SCENARIOS / "circular.yaml"
    short = {"duration": 3.0}
    engine = _finite(bm.simulate(path, "nmpc", short))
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
    r = _finite(bm.simulate(path, "fixed", {"duration": 8.0, "mujoco.floor_friction": mu,
                                            "controller.wheel_pd.torque_max": limit}))
    e = np.hypot(r.log["e_x"], r.log["e_y"])
    assert _max_slip(r) > 0.1  # it does slip
    assert e[-100:].max() < 0.05 < e[:50].max() and r.faults == 0


def _same_as_plant(path, over, rel=0.02):
    """The engine run of `over` (finite log), its position IAE within `rel` of the plant's."""
    r = _finite(bm.simulate(path, "fixed", over))
    iae, iae_p = r.metrics["position_iae_m_s"], backstep.simulate(path, "fixed", over).metrics["position_iae_m_s"]
    assert abs(iae / iae_p - 1) < rel, (over, iae, iae_p)
    return r


def test_the_engine_loop_runs_the_scenarios_sensors():
    # sensors.* on the engine's state: a delay of 3 periods hands the controller row k - 3's true state,
    # exactly; odometry dead-reckons the engine's pose from its wheel joints' angles (the encoders).
    path = SCENARIOS / "circular.yaml"
    late = _finite(bm.simulate(path, "fixed", {"duration": 3.0, "sensors.delay": 0.03}))
    for c, m in (("x", "x_m"), ("y", "y_m"), ("theta", "theta_m"), ("v", "v_m"), ("omega", "omega_m")):
        assert np.array_equal(late.log[m][3:], late.log[c][:-3]), c
    odo = _same_as_plant(path, {"duration": 6.0, "sensors.feedback": "odometry"})
    drift = np.hypot(odo.log["x_m"] - odo.log["x"], odo.log["y_m"] - odo.log["y"])
    assert 1e-5 < drift.max() < 5e-3  # the engine's rolling wheels: a few mm, and not the truth itself
    noisy = _same_as_plant(path, {"duration": 6.0, "sensors.pose_noise": [0.002, 0.002, 0.002], "sensors.seed": 3})
    assert 0 < np.std(noisy.log["x_m"] - noisy.log["x"]) < 0.004
    _same_as_plant(path, {"duration": 6.0, "sensors.delay": 0.01})


def test_the_engine_loop_runs_the_scenarios_motor_model():
    # plant.actuator.* between the command and the engine: the logged applied torque is the lag of the
    # commanded one, exactly as the plant's first-order lag over a held period.
    path = SCENARIOS / "circular.yaml"
    T = 0.01
    for Ta in (0.01, 0.02):
        r = _same_as_plant(path, {"duration": 6.0, "plant.actuator.time_constant": Ta})
        for side in ("r", "l"):
            asked, applied = r.log[f"tau_{side}"], r.log[f"tau_{side}_applied"]
            assert applied[0] == 0.0  # the motors start at rest
            expected = asked[:-1] + (applied[:-1] - asked[:-1]) * math.exp(-T / Ta)
            assert np.allclose(applied[1:], expected, rtol=1e-9, atol=1e-12), side
            assert np.max(np.abs(applied - asked)) > 0.5  # a lag the controller feels
    # The torque-speed limit at the engine's wheel speeds: never above the stall torque.
    s = _finite(bm.simulate(path, "fixed", {"duration": 3.0, "plant.actuator.stall_torque": 3.0,
                                            "plant.actuator.no_load_speed": 20.0}))
    applied = np.concatenate([s.log["tau_r_applied"], s.log["tau_l_applied"]])
    assert np.abs(applied).max() <= 3.0 + 1e-12 < np.abs(np.concatenate([s.log["tau_r"], s.log["tau_l"]])).max()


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
    r = _finite(bm.simulate(ROBOTS / "small_wheels.yaml", "fixed", {"duration": 8.0}, model=model, **names))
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


def _resting_robot():
    """The generated robot of the circular scenario, at rest on its supports; its free joint's qpos address."""
    cfg = backstep.load_scenario(SCENARIOS / "circular.yaml")
    robot = bm.make_robot(cfg)
    robot.reset()
    qa = int(robot.model.jnt_qposadr[robot._free])
    return cfg, robot, qa


def _check(robot, guard, t=1.0):
    state = robot.state()
    guard.check(t, state, robot.extras())


def test_a_robot_off_its_wheels_ends_the_run_with_the_cause_and_the_time():
    from backstep.mujoco.loop import _EngineGuard

    cfg, robot, qa = _resting_robot()
    guard = _EngineGuard(robot, cfg.control_period)
    _check(robot, guard)  # at rest: on its wheels, both loaded
    # Pitched about the axle by just under, then just over, the tumble angle.
    for angle in (bm.TUMBLE_ANGLE - 0.02, bm.TUMBLE_ANGLE + 0.02):
        quat = np.zeros(4)
        mujoco.mju_axisAngle2Quat(quat, np.array([0.0, 1.0, 0.0]), angle)
        robot.data.qpos[qa + 3:qa + 7] = quat
        state, extras = robot.state(), robot.extras()
        assert abs(extras[bm.EXTRA_COLUMNS.index("pitch")]) == pytest.approx(angle, abs=1e-3)
        guard = _EngineGuard(robot, cfg.control_period)
        if angle < bm.TUMBLE_ANGLE:
            guard.check(2.5, state, extras)  # steep, but on its wheels (a wheel may be unloaded for a while)
            continue
        with pytest.raises(bm.EngineError, match=r"tumbled at t = 2\.5 s \(pitch") as e:
            guard.check(2.5, state, extras)
        assert e.value.cause == "tumbled" and e.value.t == 2.5


def test_a_wheel_off_the_floor_for_good_ends_the_run_and_a_short_lift_does_not():
    from backstep.mujoco.loop import _EngineGuard

    cfg, robot, qa = _resting_robot()
    T = cfg.control_period
    robot.data.qpos[qa + 2] += 0.5  # the whole robot half a metre above the floor: no wheel loaded
    limit = round(bm.AIRBORNE_SECONDS / T)
    guard = _EngineGuard(robot, T)
    state = robot.state()
    extras = robot.extras()
    assert extras[bm.EXTRA_COLUMNS.index("normal_r")] == 0.0 and extras[bm.EXTRA_COLUMNS.index("slip_r")] == 0.0
    for k in range(limit - 1):  # up to AIRBORNE_SECONDS less one period: a bump, carried on
        guard.check(k * T, state, extras)
    with pytest.raises(bm.EngineError, match=r"right wheel has carried no load since t = 0 s") as e:
        guard.check((limit - 1) * T, state, extras)
    assert e.value.cause == "airborne"
    # One loaded period resets the count.
    guard = _EngineGuard(robot, T)
    for k in range(limit - 1):
        guard.check(k * T, state, extras)
    robot.data.qpos[qa + 2] -= 0.5
    guard.check(limit * T, robot.state(), robot.extras())
    assert guard.unloaded == [0, 0]


def test_a_non_finite_engine_state_is_an_error_not_a_log_row():
    from backstep.mujoco.loop import _EngineGuard

    cfg, robot, qa = _resting_robot()
    state, extras = robot.state(), robot.extras()
    for i, bad in ((3, math.nan), (0, math.inf)):
        s = state.copy()
        s[i] = bad
        with pytest.raises(bm.EngineError, match=r"not finite at t = 0\.5 s") as e:
            _EngineGuard(robot, cfg.control_period).check(0.5, s, extras)
        assert e.value.cause == "non-finite" and ("v" if i == 3 else "x") in str(e.value)
    robot.data.qvel[0] = math.nan
    with pytest.raises(bm.EngineError, match="qvel is not finite") as e:
        bm.loop._check_engine(robot, 0.5, [])
    assert e.value.cause == "non-finite"


_SMALL = dict(right_wheel="drive_R", left_wheel="drive_L", base="base_link")
_NOSE_WHEEL = """      <body name="nose_wheel" pos="0.18 0 -0.05">
        <joint name="nose_hinge" type="hinge" axis="0 1 0"/>
        <geom name="nose_tyre" type="cylinder" size="0.02 0.01" euler="90 0 0" friction="0.9 0.005 0.0001"/>
      </body>
"""


def _small_wheels_variant(tmp_path, *, nose_wheel=False, ctrlrange=None):
    xml = (ROBOTS / "small_wheels.xml").read_text()
    if nose_wheel:  # a hinged wheel with friction ahead of the axle, on the floor beside the caster
        xml = xml.replace('      <body name="wheel_R"', _NOSE_WHEEL + '      <body name="wheel_R"', 1)
    if ctrlrange is not None:
        xml = xml.replace('gear="2"/>', f'gear="2" ctrlrange="{-ctrlrange} {ctrlrange}"/>')
    path = tmp_path / "variant.xml"
    path.write_text(xml)
    return path


def test_a_third_wheel_on_the_floor_is_refused_or_run_with_a_warning(tmp_path):
    plain = bm.EngineRobot.from_file(ROBOTS / "small_wheels.xml", **_SMALL)
    plain.reset()
    assert plain.extra_supports() == []  # its rear ball is frictionless: the planar model's caster
    model = _small_wheels_variant(tmp_path, nose_wheel=True)
    robot = bm.EngineRobot.from_file(model, **_SMALL)
    robot.reset()
    said, = robot.extra_supports()
    assert "'nose_wheel'" in said and "friction" in said
    over = {"duration": 2.0}
    with pytest.raises(bm.ModelError, match=r"body 'nose_wheel'.*planar model has only the two wheels"):
        bm.simulate(ROBOTS / "small_wheels.yaml", "fixed", over, model=model, **_SMALL)
    r = _finite(bm.simulate(ROBOTS / "small_wheels.yaml", "fixed", over, model=model, on_mismatch="warn", **_SMALL))
    assert len(r.warnings) == 1 and "'nose_wheel'" in r.warnings[0]
    r.write_metrics_json(tmp_path / "metrics.json")
    assert json.loads((tmp_path / "metrics.json").read_text())["warnings"] == r.warnings
    with pytest.raises(ValueError, match="on_mismatch = 'maybe'"):
        bm.simulate(ROBOTS / "small_wheels.yaml", "fixed", over, model=model, on_mismatch="maybe", **_SMALL)


def test_the_log_holds_the_torque_the_engine_applied_not_the_one_asked(tmp_path):
    # Motors limited to ctrl 1 x gear 2 = 2 N m at the wheel, the controller allowed 3.5 N m.
    model = _small_wheels_variant(tmp_path, ctrlrange=1.0)
    robot = bm.EngineRobot.from_file(model, **_SMALL)
    assert robot.torque_limit() == pytest.approx(2.0)
    assert np.allclose(robot.delivered([3.5, -0.7]), [2.0, -0.7])
    robot.reset()
    robot.apply_torque([3.5, -3.5])
    robot.step()
    engine = [w.sign * robot.data.qfrc_actuator[w.dof] for w in (robot.right, robot.left)]
    assert np.allclose(engine, robot.delivered([3.5, -3.5]), atol=1e-12)  # what MuJoCo applied
    over = {"duration": 3.0, "controller.wheel_pd.torque_max": 3.5}
    with pytest.raises(bm.ModelError, match=r"deliver at most 2 N m.*torque_max = 3\.5: set it to 2 or less"):
        bm.simulate(ROBOTS / "small_wheels.yaml", "fixed", over, model=model, **_SMALL)
    r = _finite(bm.simulate(ROBOTS / "small_wheels.yaml", "fixed", over, model=model, on_mismatch="warn", **_SMALL))
    asked = np.abs(np.concatenate([r.log["tau_r"], r.log["tau_l"]]))
    applied = np.abs(np.concatenate([r.log["tau_r_applied"], r.log["tau_l_applied"]]))
    assert asked.max() > 2.5 and applied.max() <= 2.0 + 1e-12  # asked above what the motors have
    assert np.array_equal(applied, np.minimum(asked, 2.0))
    assert r.warnings and "deliver at most 2" in r.warnings[0]
