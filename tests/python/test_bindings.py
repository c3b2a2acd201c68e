"""The bindings are wired right: the core's pieces agree with each other through Python.

A smoke check of the wiring (Lagrange vs Newton-Euler, kinematics round
trips, a hand-written control loop against the C++ loop), not a re-test of
the mathematics, which the C++ tests cover.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import backstep


def test_lagrange_and_newton_euler_agree():
    rng = np.random.default_rng(1)
    robot = backstep.RobotParams(chassis_mass=21.0, com_offset=0.08)
    friction = backstep.WheelFriction(viscous=0.03)
    reduced = backstep.ReducedDynamics(robot, friction)
    for _ in range(20):
        eta = rng.uniform(-1.0, 1.0, 2)
        tau = rng.uniform(-5.0, 5.0, 2)
        theta = rng.uniform(-math.pi, math.pi)
        lag = backstep.lagrange_acceleration(robot, eta, tau, theta, friction)
        ne = backstep.newton_euler_acceleration(robot, eta, tau, friction)
        red = reduced.acceleration(eta, tau)
        assert lag.shape == (2,)
        np.testing.assert_allclose(lag, ne, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(red, ne, rtol=1e-10, atol=1e-12)
    sol = backstep.newton_euler_solve(robot, [0.5, 0.3], [1.0, -0.5])
    np.testing.assert_allclose(sol["acceleration"], backstep.newton_euler_acceleration(robot, [0.5, 0.3], [1.0, -0.5]))
    assert sol["traction_force"].shape == (2,)
    assert backstep.kinetic_energy(robot, [0.5, 0.0]) > 0


def test_kinematics_round_trips():
    geometry = backstep.WheelGeometry(wheel_radius=0.1, half_track=0.25)
    body = np.array([0.4, -0.7])
    np.testing.assert_allclose(backstep.wheel_to_body(geometry, backstep.body_to_wheel(geometry, body)), body)
    robot = backstep.RobotParams()
    np.testing.assert_allclose(backstep.wheel_to_body(robot, [2.0, 2.0]), [robot.wheel_radius * 2.0, 0.0])
    pose = np.array([1.0, 2.0, 0.3])
    moved = backstep.integrate_arc(pose, [0.5, 0.0], 2.0)
    np.testing.assert_allclose(moved, [1.0 + math.cos(0.3), 2.0 + math.sin(0.3), 0.3])
    np.testing.assert_allclose(backstep.tracking_error(pose, pose), np.zeros(3))
    ahead = backstep.tracking_error([1.0 + math.cos(0.3), 2.0 + math.sin(0.3), 0.3], pose)
    np.testing.assert_allclose(ahead, [1.0, 0.0, 0.0], atol=1e-15)
    assert backstep.velocity_map(0.0).shape == (3, 2)
    assert backstep.wrap_angle(3 * math.pi) == pytest.approx(math.pi)


def test_plant_matches_its_dynamics():
    params = backstep.PlantParams(robot=backstep.RobotParams(), friction=backstep.WheelFriction(0.02),
                                  disturbance=backstep.TorqueDisturbance(bias=[0.1, -0.1]))
    plant = backstep.Plant(params)
    s = np.array([0.0, 0.0, 0.2, 0.3, 0.1])
    tau = np.array([1.0, 0.5])
    ds = plant.derivative(0.0, s, tau)
    np.testing.assert_allclose(ds[3:], plant.dynamics.acceleration(s[3:], tau + params.disturbance.at(0.0)))
    np.testing.assert_allclose(ds[:3], backstep.pose_rate(s[:3], s[3:]))
    new, status = plant.step(s, tau, 0.0, 0.01, 10)
    assert status == backstep.Status.ok and new.shape == (5,) and new[3] > s[3]
    assert params.robot.chassis_mass == 17.0
    params.robot.chassis_mass = 20.0  # nested fields are editable in place
    assert params.robot.chassis_mass == 20.0


def test_trajectories_sample():
    circle = backstep.CircularTrajectory()
    r = circle.sample(0.0)
    np.testing.assert_allclose(r.pose, [0.0, -1.5, 0.0], atol=1e-15)
    assert r.v == pytest.approx(0.5) and r.omega == pytest.approx(0.5 / 1.5)
    assert set(r.to_dict()) == {"pose", "v", "omega", "v_dot", "omega_dot", "at_rest"}
    assert r.at_rest is False
    line = backstep.LinearTrajectory(start=[0, 0], heading=0.0, speed=1.0)
    np.testing.assert_allclose(line.sample(2.0).pose, [2.0, 0.0, 0.0])
    sine = backstep.SinusoidalTrajectory()
    assert sine.sample(0.0).pose[2] == pytest.approx(math.atan2(0.5, 0.5))
    rect = backstep.WaypointTrajectory.polygon([[0, 0], [4, 0], [4, 3], [0, 3]], speed=0.5)
    assert rect.end_time == pytest.approx(28.0) and rect.points.shape == (5, 3)
    spline = backstep.WaypointTrajectory([[0, 0, 0], [1, 1, 0], [2, 2, 1]], backstep.WaypointTrajectory.Interpolation.cubic)
    assert spline.sample(1.0).v > 0
    built = backstep.make_trajectory(backstep.paper_scenario("circular").trajectory)
    assert isinstance(built, backstep.CircularTrajectory)


def test_a_python_loop_reproduces_the_cpp_loop():
    """Controller.step + Plant.step by hand give the C++ Simulation's log, row for row."""
    cfg = backstep.paper_scenario("sinusoidal")
    cfg.duration = 1.0
    expected = backstep.simulate(cfg, "fixed").log
    trajectory = backstep.make_trajectory(cfg.trajectory)
    plant = backstep.Plant(backstep.plant_params(cfg))
    controller = backstep.make_controller(cfg, "fixed")
    assert controller.name == "fixed" and isinstance(controller, backstep.Controller)
    T = cfg.control_period
    state = np.concatenate([cfg.initial_pose, cfg.initial_velocity])
    controller.reset(state)
    for k in range(expected.rows):
        t = k * T
        ref = trajectory.sample(t)
        out = controller.step(ref, state, T)
        assert not backstep.is_fault(out.status)
        np.testing.assert_array_equal(state[:3], [expected["x"][k], expected["y"][k], expected["theta"][k]])
        np.testing.assert_array_equal(out.torque, [expected["tau_r"][k], expected["tau_l"][k]])
        np.testing.assert_array_equal(out.error, [expected["e_x"][k], expected["e_y"][k], expected["e_theta"][k]])
        np.testing.assert_array_equal(out.command, [expected["v_c"][k], expected["omega_c"][k]])
        np.testing.assert_array_equal(out.gains, [expected["k_x"][k], expected["k_y"][k], expected["k_theta"][k]])
        np.testing.assert_array_equal(out.velocity_error, [expected["e_v"][k], expected["e_omega"][k]])
        assert int(out.status) == int(expected["status"][k])
        state, status = plant.step(state, out.torque, t, T, cfg.substeps)
        assert status == backstep.Status.ok


def test_kanayama_and_wheel_pd_compose():
    gains = backstep.KanayamaGains(k_x=1.0, k_y=55.0, k_theta=15.0)
    kin = backstep.KanayamaController(backstep.VelocityLimits(accel_max=math.inf, alpha_max=math.inf))
    ref = backstep.ReferenceSample(pose=[1.0, 0.0, 0.0], v=0.5, omega=0.0)
    k = kin.step(ref, [0.0, 0.0, 0.0], gains, 0.01)
    np.testing.assert_allclose(k.command, backstep.kanayama_law(k.error, 0.5, 0.0, gains))
    pd = backstep.WheelPd(backstep.WheelPdParams(kp=[2.0, 2.0], kd=[0.0, 0.0], torque_max=100.0))
    w = pd.step([1.0, 1.0], [0.0, 0.0], 0.01)
    np.testing.assert_allclose(w.torque, [2.0, 2.0])
    tau, saturated = backstep.saturate_torque([10.0, 5.0], 5.0, True)
    assert saturated and np.allclose(tau, [5.0, 2.5])
    assert backstep.kanayama_lyapunov([0.0, 0.0, 0.0], 55.0) == 0.0


def test_gain_tuner_bindings():
    tuner = backstep.GainTuner(backstep.GainTunerParams(), backstep.KanayamaGains())
    before = tuner.gain_vector.copy()
    G = backstep.kinematic_sensitivity(0.01)
    D = backstep.command_gain_sensitivity(np.array([0.1, 0.2, 0.05]), 0.5)
    status = tuner.step(np.array([0.1, 0.2, 0.05]), G, D, 0.01)
    assert not backstep.is_fault(status)
    assert tuner.gain_vector[0] == before[0]  # K_x is frozen by default
    assert not np.array_equal(tuner.gain_vector, before)


def test_config_fields_are_editable():
    cfg = backstep.ScenarioConfig()
    cfg.trajectory.type = backstep.TrajectoryConfig.Type.circular
    cfg.trajectory.radius = 2.0
    cfg.initial_pose = [0.0, 0.0, 0.5]
    cfg.controller.type = "fixed"
    cfg.duration = 1.0
    assert cfg.trajectory.radius == 2.0 and cfg.periods() == 100
    copy = cfg.copy()
    copy.trajectory.radius = 3.0
    assert cfg.trajectory.radius == 2.0
    r = backstep.simulate(cfg)
    assert r.log["theta"][0] == pytest.approx(0.5)
    assert {k.path for k in backstep.scenario_keys()} >= {"duration", "controller.gains.k_y", "trajectory.type"}


def test_sigmoid_net_bindings():
    net = backstep.SigmoidNet(backstep.TrainOptions(learning_rate=0.1))
    net.initialize(3, 0.0)
    x = np.linspace(-0.5, 0.5, backstep.SigmoidNet.inputs)
    target = np.full(backstep.SigmoidNet.outputs, 0.2)
    assert net.forward(x) == backstep.Status.ok
    first = net.loss(target)
    for _ in range(50):
        net.forward(x)
        net.train(target)
    net.forward(x)
    assert net.loss(target) < first
    J, status = net.jacobian()
    assert J.shape == (backstep.SigmoidNet.outputs, backstep.SigmoidNet.inputs) and status == backstep.Status.ok
    copy = backstep.SigmoidNet()
    copy.from_text(net.to_text())
    np.testing.assert_array_equal(copy.V, net.V)
    np.testing.assert_array_equal(copy.W, net.W)
    with pytest.raises(ValueError, match="from_text"):
        copy.from_text("not a network")


def test_computed_torque_and_excitation_sections_are_the_yaml_keys(scenarios):
    """controller.computed_torque, .nn_computed_torque and the pre-training run
    are attributes of ControllerConfig, the same parameters as their YAML keys."""
    base = backstep.load_scenario(str(scenarios / "circular.yaml"))
    cc = base.controller
    assert isinstance(cc.computed_torque, backstep.ComputedTorqueLoop)
    assert isinstance(cc.nn_computed_torque, backstep.NnComputedTorqueLoop)
    assert isinstance(cc.nn_computed_torque.tuning, backstep.FierroLewisTuning)
    assert isinstance(cc.excitation, backstep.ExcitationParams)
    assert list(cc.computed_torque.k4) == [30.0, 30.0]
    assert cc.nn_computed_torque.tuning.f == 10.0
    assert cc.excitation.epochs == 30

    by_attribute = base.copy()
    by_attribute.duration = 3.0
    ct = by_attribute.controller.computed_torque
    ct.k4 = [50.0, 40.0]
    nn = by_attribute.controller.nn_computed_torque
    nn.tuning.f = 20.0
    nn.k_z = 0.05
    by_attribute.controller.computed_torque = ct
    by_attribute.controller.nn_computed_torque = nn
    keys = {"duration": 3.0, "controller.computed_torque.k4_v": 50, "controller.computed_torque.k4_omega": 40,
            "controller.nn_computed_torque.learning_rate_w": 20, "controller.nn_computed_torque.k_z": 0.05}
    for controller in ("computed-torque", "nn-computed-torque"):
        a = backstep.simulate(by_attribute, controller)
        b = backstep.simulate(scenarios / "circular.yaml", controller, keys)
        c = backstep.simulate(scenarios / "circular.yaml", controller, {"duration": 3.0})
        np.testing.assert_array_equal(a.log.array, b.log.array)
        assert not np.array_equal(a.log.array, c.log.array), controller  # the change mattered

    bad = backstep.ComputedTorqueLoop()
    bad.k4 = [0.0, 1.0]
    with pytest.raises(ValueError, match="k4_v"):
        bad.validate()
    ex = backstep.ExcitationParams()
    ex.hold_max = ex.hold_min / 2
    with pytest.raises(ValueError, match="hold_max"):
        ex.validate()
