// Scenarios: the ScenarioConfig struct, the YAML loader, runs of the closed
// loop with their log exposed as a numpy view, and ConfigError.
#include <exception>
#include <stdexcept>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "backstep/closed_loop_sensitivity.hpp"
#include "backstep/scenario.hpp"
#include "backstep_io/config_loader.hpp"
#include "backstep_io/output.hpp"
#include "common.hpp"
#include "run_handle.hpp"

namespace backstep::python {
namespace {

namespace fs = std::filesystem;
using S = double;
using V2 = Vec2<S>;

// From Python the overrides are the `overrides=` argument, so their errors say so
// (`overrides: controller.gains.k_yy: unknown key ...`), not the CLI's `--set`.
constexpr const char* kPythonOverridesName = "overrides";

/// The adaptive controllers' sections of controller: (their types are bound in bind_control / bind_extras).
template <class CC>
void bind_adaptive_sections(py::class_<CC>& cc) {
  cc.def_readwrite("adaptive", &CC::adaptive, "the gain tuner of the adaptive controllers (controller.adaptive)");
  cc.def_readwrite("direct_model", &CC::direct_model, "the network of adaptive-nn (controller.direct_model)");
  cc.def_readwrite("nn_learning_rate", &CC::nn_learning_rate, "adaptive-nn's learning rates [k_x, k_y, k_theta]");
  cc.def_readwrite("pretrain", &CC::pretrain, "adaptive-nn: identify on the plant at construction when no weights");
  cc.def_readwrite("direct_model_weights_text", &CC::direct_model_weights_text,
                   "adaptive-nn's start weights in SigmoidNet's text format ('' = pre-train)");
}

/// controller.computed_torque, controller.nn_computed_torque and the
/// identification run (controller.direct_model.pretrain in YAML): their
/// types and ControllerConfig's attributes.
template <class CC>
void bind_controller_sections(py::module_& m, py::class_<CC>& cc) {
  using CT = ComputedTorqueLoop<S>;
  py::class_<CT>(m, "ComputedTorqueLoop", "The inner loop of computed-torque (controller.computed_torque).")
      .def(py::init<>())
      .def_readwrite("k4", &CT::k4, "K4 = diag(k4_v, k4_omega) [1/s], the velocity error's decay rates")
      .def_readwrite("model_viscous_friction", &CT::model_viscous_friction,
                     "viscous wheel friction b_w the model assumes [N m s/rad]; 0 = none")
      .def("validate", [](const CT& p) { check(p.validate()); }, kValidateDoc);

  using FL = FierroLewisTuning<S>;
  py::class_<FL>(m, "FierroLewisTuning", "Learning rates and bounds of the network's tuning law.")
      .def(py::init<>())
      .def_readwrite("f", &FL::f, "F = f I, output layer [N m/rad]")
      .def_readwrite("g", &FL::g, "G = g I, hidden layer [1/(N m rad)]")
      .def_readwrite("kappa", &FL::kappa, "e-modification [s/rad]")
      .def_readwrite("w_max", &FL::w_max, "projection bound ||W||_F [N m]")
      .def_readwrite("v_max", &FL::v_max, "projection bound ||V||_F [-]")
      .def("validate", [](const FL& p) { check(p.validate()); }, kValidateDoc);

  using NT = NnComputedTorqueLoop<S>;
  py::class_<NT>(m, "NnComputedTorqueLoop",
                 "Network, tuning law and wheel gain of nn-computed-torque (controller.nn_computed_torque).")
      .def(py::init<>())
      .def_readwrite("k4", &NT::k4, "K_w = diag(k_R, k_L) [N m s/rad] on the wheel-speed error")
      .def_readwrite("tuning", &NT::tuning, "FierroLewisTuning: F, G, kappa and the projection bounds")
      .def_readwrite("k_z", &NT::k_z, "K_z [N m s/rad] of the robust term")
      .def_readwrite("z_m", &NT::z_m, "Z_M [-] of the robust term")
      .def_readwrite("speed_scale", &NT::speed_scale, "v_s [m/s]")
      .def_readwrite("turn_scale", &NT::turn_scale, "omega_s [rad/s]")
      .def_readwrite("accel_scale", &NT::accel_scale, "a_s [m/s^2]")
      .def_readwrite("alpha_scale", &NT::alpha_scale, "alpha_s [rad/s^2]")
      .def_readwrite("seed", &NT::seed, "V's initialisation")
      .def_readwrite("init_scale", &NT::init_scale, "V uniform +-init_scale; 0 = 1/sqrt(6)")
      .def_readwrite("learn_when_saturated", &NT::learn_when_saturated, "tune also while a torque saturates")
      .def("validate", [](const NT& p) { check(p.validate()); }, kValidateDoc);

  using EX = ExcitationParams<S>;
  py::class_<EX>(m, "ExcitationParams",
                 "The identification run that pre-trains adaptive-nn's network (controller.direct_model.pretrain).")
      .def(py::init<>())
      .def_readwrite("duration", &EX::duration, "[s] of excitation")
      .def_readwrite("speed_amplitude", &EX::speed_amplitude, "fraction of the model's speed scale")
      .def_readwrite("turn_amplitude", &EX::turn_amplitude, "fraction of the model's turn scale")
      .def_readwrite("hold_min", &EX::hold_min, "[s]")
      .def_readwrite("hold_max", &EX::hold_max, "[s]")
      .def_readwrite("seed", &EX::seed, "of the random commands and the shuffle")
      .def_readwrite("epochs", &EX::epochs, "passes of SGD over the shuffled data")
      .def_readwrite("learning_rate", &EX::learning_rate, "offline SGD step")
      .def("validate", [](const EX& p) { check(p.validate()); }, kValidateDoc);

  bind_enum<LatencyPredictor>(m, "LatencyPredictor", false, "How latency compensation predicts the state.",
                              {{"commands", LatencyPredictor::commands}, {"model", LatencyPredictor::model}});
  using LC = LatencyCompensation<S>;
  py::class_<LC>(m, "LatencyCompensation",
                 "Predict the measured state forward over `delay` from the controller's own output history "
                 "(controller.latency_compensation).")
      .def(py::init([](S delay, LatencyPredictor predictor, S correction_time_constant, const RobotParams<S>& robot) {
             LC l{delay, predictor, correction_time_constant, robot};
             check(l.validate());
             return l;
           }),
           py::arg("delay") = 0.0, py::arg_v("predictor", LatencyPredictor::model, "LatencyPredictor.model"),
           py::arg("correction_time_constant") = LC{}.correction_time_constant,
           py::arg_v("robot", RobotParams<S>{}, "RobotParams()"))
      .def_readwrite("delay", &LC::delay, "[s]; 0 = off")
      .def_readwrite("predictor", &LC::predictor, "LatencyPredictor.model or .commands")
      .def_readwrite("correction_time_constant", &LC::correction_time_constant,
                     "[s] low-pass of the model predictor's error correction")
      .def_readwrite("robot", &LC::robot, "the nominal robot of the model predictor (make_controller fills it)")
      .def("validate", [](const LC& p) { check(p.validate()); }, kValidateDoc);

  using PF = PoseFilterParams<S>;
  py::class_<PF>(m, "PoseFilterParams",
                 "Complementary filter of the measured pose (controller.pose_filter): dead-reckoned with the "
                 "measured velocity, pulled to the fix with gain dt / (time_constant + dt).")
      .def(py::init([](S time_constant) {
             PF p{time_constant};
             check(p.validate());
             return p;
           }),
           py::arg("time_constant") = 0.0)
      .def_readwrite("time_constant", &PF::time_constant, "tau [s]; 0 = off")
      .def("validate", [](const PF& p) { check(p.validate()); }, kValidateDoc);

  cc.def_readwrite("computed_torque", &CC::computed_torque, "K4 and nominal friction of computed-torque")
      .def_readwrite("nn_computed_torque", &CC::nn_computed_torque, "network, tuning law and K_w of nn-computed-torque")
      .def_readwrite("excitation", &CC::excitation, "adaptive-nn's identification run (pre-training)")
      .def_readwrite("latency_compensation", &CC::latency_compensation, "LatencyCompensation of any controller type")
      .def_readwrite("pose_filter", &CC::pose_filter, "PoseFilterParams of any controller type")
      .def_readwrite("watchdog_timeout", &CC::watchdog_timeout,
                     "[s] without a valid measurement before braking to rest (controller.watchdog.timeout; inf: off)");
}

// ---------------------------------------------------------------------------
// ConfigError: a ValueError subclass carrying file, line, key and detail.
PyObject* g_config_error = nullptr;

void bind_errors(py::module_& m) {
  g_config_error = py::exception<io::ConfigError>(m, "ConfigError", PyExc_ValueError).release().ptr();
  py::setattr(py::handle(g_config_error), "__doc__",
              py::str("A scenario configuration problem, located: str(e) is 'FILE:LINE: DETAIL'. Attributes: file, "
                      "line (0 if unknown), key (dotted path, '' if not about one key), detail."));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::ConfigError& e) {
      py::handle type(g_config_error);
      py::object inst = type(py::str(e.what()));
      inst.attr("file") = py::str(e.file);
      inst.attr("line") = py::int_(e.line);
      inst.attr("key") = py::str(e.key);
      inst.attr("detail") = py::str(e.detail);
      PyErr_SetObject(type.ptr(), inst.ptr());
    }
  });
}

// ---------------------------------------------------------------------------
void bind_config(py::module_& m) {
  using TC = TrajectoryConfig;
  py::class_<TC> tc(m, "TrajectoryConfig", "The reference trajectory of a scenario (the `trajectory:` section).");
  bind_enum<TC::Type>(tc, "Type", false, "trajectory.type",
                      {{"linear", TC::Type::linear},
                       {"sinusoidal", TC::Type::sinusoidal},
                       {"rectangular", TC::Type::rectangular},
                       {"circular", TC::Type::circular},
                       {"waypoints", TC::Type::waypoints}});
  using Points = Eigen::Matrix<S, Eigen::Dynamic, 3, Eigen::RowMajor>;
  tc.def(py::init<>())
      .def_readwrite("type", &TC::type, "TrajectoryType: which shape, and so which fields apply")
      .def_readwrite("start", &TC::start, "[m] start point (linear, sinusoidal)")
      .def_readwrite("heading", &TC::heading, "[rad] (linear)")
      .def_readwrite("speed", &TC::speed, "[m/s] (linear, rectangular, circular)")
      .def_readwrite("forward_speed", &TC::forward_speed, "u [m/s] (sinusoidal)")
      .def_readwrite("amplitude", &TC::amplitude, "A [m] (sinusoidal)")
      .def_readwrite("angular_frequency", &TC::angular_frequency, "w [rad/s] (sinusoidal)")
      .def_readwrite("corners", &TC::corners, "list of [x, y] (rectangular)")
      .def_readwrite("closed", &TC::closed, "back to the first corner (rectangular)")
      .def_readwrite("centre", &TC::centre, "[m] (circular)")
      .def_readwrite("radius", &TC::radius, "[m] (circular)")
      .def_readwrite("start_angle", &TC::start_angle, "[rad] polar angle of the start point (circular)")
      .def_readwrite("direction", &TC::direction, "+1 counter-clockwise, -1 clockwise (circular)")
      .def_property(
          "waypoints",
          [](const TC& c) {
            Points p(Eigen::Index(c.waypoints.size()), 3);
            for (std::size_t i = 0; i < c.waypoints.size(); ++i)
              p.row(Eigen::Index(i)) << c.waypoints[i].t, c.waypoints[i].x, c.waypoints[i].y;
            return p;
          },
          [](TC& c, const Points& p) {
            c.waypoints.clear();
            for (Eigen::Index i = 0; i < p.rows(); ++i) c.waypoints.push_back({p(i, 0), p(i, 1), p(i, 2)});
          },
          "N x 3 array of [t, x, y] (waypoints)")
      .def_readwrite("interpolation", &TC::interpolation, "WaypointTrajectory.Interpolation (waypoints)")
      .def_readwrite("motion", &TC::motion, "Motion (waypoints): forward, reverse or autodetect");

  using CC = ControllerConfig;
  py::class_<CC> cc(m, "ControllerConfig", "The `controller:` section: type, back-stepping parameters, ...");
  cc.def(py::init<>())
      .def_readwrite("type", &CC::type, "one of controller_types()")
      .def_readwrite("backstepping", &CC::backstepping, "gains, limits, wheel_pd (geometry: the nominal robot's)");
  bind_adaptive_sections(cc);
  bind_controller_sections(m, cc);

  bind_enum<Feedback>(m, "Feedback", false, "Where the controller's pose comes from.",
                      {{"truth", Feedback::truth}, {"odometry", Feedback::odometry}});
  using SP = SensorParams<S>;
  py::class_<SP>(m, "SensorParams",
                 "What the controller sees (the `sensors:` section): feedback, encoders, noise, delay, dropout, "
                 "blackout. All off by default (the true state).")
      .def(py::init<>())
      .def_readwrite("feedback", &SP::feedback, "Feedback.truth or Feedback.odometry")
      .def_readwrite("encoder_ticks_per_rev", &SP::encoder_ticks_per_rev, "0 = exact wheel angles")
      .def_readwrite("pose_noise", &SP::pose_noise, "[sigma_x m, sigma_y m, sigma_theta rad]")
      .def_readwrite("velocity_noise", &SP::velocity_noise, "[sigma_v m/s, sigma_omega rad/s]")
      .def_readwrite("delay", &SP::delay, "[s], a whole number of control periods")
      .def_readwrite("dropout", &SP::dropout, "probability per period that a measurement is lost")
      .def_readwrite("blackout", &SP::blackout, "[t_start, t_end) [s] of lost measurements; [inf, inf] = none")
      .def_readwrite("seed", &SP::seed, "of the noise and the dropouts")
      .def_readwrite("odometry_geometry", &SP::odometry_geometry, "R, L the odometry integrates with")
      .def("ideal", &SP::ideal, "True when the controller sees the true state.")
      .def("validate", [](const SP& p, S period) { check(p.validate(period)); }, py::arg("control_period"), "Raise ValueError naming the key if a setting is out of range (the delay must be a whole number of control periods).");
  py::class_<SensorModel<S>>(m, "SensorModel", "The measurement chain of a SensorParams, one period at a time.")
      .def(py::init<const SP&, S>(), py::arg("params"), py::arg("control_period"))
      .def("reset", &SensorModel<S>::reset, py::arg("truth"), "Start over at the true state at t = 0.")
      .def("measure", &SensorModel<S>::measure, py::arg("period"), py::arg("truth"), py::arg("wheel_angle_change"),
           "What the controller gets at period k from the true state and the wheel angle change of the period "
           "that just ended (NaN when lost).")
      .def_property_readonly("odometry", &SensorModel<S>::odometry, "The dead-reckoned pose.");
  using MC = MujocoConfig;
  py::class_<MC>(m, "MujocoConfig", "What only a physics engine has (the `mujoco:` section, backstep.mujoco).")
      .def(py::init<>())
      .def_readwrite("floor_friction", &MC::floor_friction, "mu, sliding friction between the wheels and the floor")
      .def_readwrite("timestep", &MC::timestep, "the engine's step [s], a divisor of the control period; 0: auto")
      .def_readwrite("payload_mass", &MC::payload_mass, "[kg] a point mass fixed to the chassis; 0 = none")
      .def_readwrite("payload_offset", &MC::payload_offset, "[m] its position from A: [forward, left, up]")
      .def("engine_timestep", &MC::engine_timestep, py::arg("control_period"),
           "The step the engine takes [s]: timestep, or the longest divisor of the control period <= 1 ms.")
      .def("validate", [](const MC& c, double control_period) { check(c.validate(control_period)); },
           py::arg("control_period"), "Raise ValueError naming the key if a value is out of range.");

  using SC = ScenarioConfig;
  py::class_<SC>(m, "ScenarioConfig",
                 "A whole scenario, as a YAML file describes it. Fields are editable; build one with "
                 "load_scenario(path), paper_scenario(name) or ScenarioConfig().")
      .def(py::init<>())
      .def_readwrite("name", &SC::name, "the scenario's name (defaults to the file's stem)")
      .def_readwrite("duration", &SC::duration, "[s]")
      .def_readwrite("initial_pose", &SC::initial_pose, "[x m, y m, theta rad]")
      .def_readwrite("initial_velocity", &SC::initial_velocity, "[v m/s, omega rad/s]")
      .def_readwrite("control_period", &SC::control_period, "T [s]")
      .def_readwrite("substeps", &SC::substeps, "RK4 steps of the plant per control period")
      .def_readwrite("trajectory", &SC::trajectory, "the reference: a TrajectoryConfig")
      .def_readwrite("robot", &SC::robot, "the controller's nominal model")
      .def_readwrite("plant", &SC::plant, "the simulated robot (model uncertainty: differs from robot)")
      .def_readwrite("controller", &SC::controller, "which controller and its settings: a ControllerConfig")
      .def_readwrite("sensors", &SC::sensors, "what the controller sees (SensorParams)")
      .def_readwrite("mujoco", &SC::mujoco, "the physics engine's settings (backstep.mujoco only)")
      .def("periods", [](const SC& s) { return s.simulation_params<S>().periods(); },
           "Control periods the run has (rows of its log).")
      .def("copy", [](const SC& s) { return SC(s); }, "An independent copy (to change without touching this one).")
      .def("__copy__", [](const SC& s) { return SC(s); })
      .def("__deepcopy__", [](const SC& s, py::dict) { return SC(s); }, py::arg("memo"))
      .def("__repr__", [](const SC& s) {
        return "<ScenarioConfig '" + s.name + "': " + repr_number(s.duration) + " s, T = " +
               repr_number(s.control_period) + " s, controller " + s.controller.type + ">";
      });

  m.def("paper_scenario", &paper_scenario, py::arg("name"),
        "One of the paper's four scenarios with the library's defaults (linear, sinusoidal, rectangular, circular).");
  m.def("paper_scenario_names", &paper_scenario_names, "The paper's four scenarios: linear, sinusoidal, rectangular, circular.");
  m.def("controller_types", &controller_types, "The controller names the library knows.");
  m.def("make_controller", &make_controller<S>, py::arg("scenario"), py::arg("type") = "",
        "The controller `type` (default: the scenario's controller.type) built for this scenario.");
  m.def("make_trajectory", &make_trajectory<S>, py::arg("config"), "The trajectory a TrajectoryConfig describes.");
  m.def("plant_params", &plant_params<S>, py::arg("scenario"), "The simulated robot of a scenario.");
  m.def("backstepping_params", &backstepping_params<S>, py::arg("scenario"),
        "The back-stepping parameters of a scenario's controller.");

  m.def(
      "load_scenario",
      [](const fs::path& path, const std::vector<std::string>& overrides, const std::string& overrides_name) {
        return io::load_scenario(path.string(), overrides, overrides_name);
      },
      py::arg("path"), py::arg_v("overrides", std::vector<std::string>{}, "[]"),
      py::arg("overrides_name") = kPythonOverridesName,
      "Load and validate a scenario YAML file; overrides are KEY=VALUE strings (the CLI's --set), and an error "
      "in one names overrides_name as its file. Raises ConfigError.");
  m.def("load_scenario_string", &io::load_scenario_string, py::arg("yaml"), py::arg("name_for_errors") = "<string>",
        py::arg_v("overrides", std::vector<std::string>{}, "[]"), py::arg("base_dir") = "",
        py::arg("overrides_name") = kPythonOverridesName,
        "The same from YAML text; name_for_errors is the file name messages show (its stem the default name).");
  m.def(
      "load_robot", [](const fs::path& path) { return io::load_robot(path.string()); }, py::arg("path"),
      "A robot file (a top-level robot: map). Raises ConfigError.");

  using KI = io::KeyInfo;
  py::class_<KI>(m, "KeyInfo", "One scenario key: path, type, unit, default, range, where it applies, meaning.")
      .def_readonly("path", &KI::path, "dotted path, e.g. \"controller.gains.k_y\"")
      .def_readonly("type", &KI::type, "e.g. \"number\", \"list of 3 numbers\", \"linear|cubic\"")
      .def_readonly("unit", &KI::unit, "SI unit, empty if dimensionless")
      .def_readonly("default_value", &KI::default_value, "as YAML would write it, or a description")
      .def_readonly("range", &KI::range, "e.g. \"> 0\", empty if any finite value")
      .def_readonly("applies_to", &KI::applies_to, "e.g. \"trajectory.type: circular\", empty if always")
      .def_readonly("description", &KI::description, "what the key sets")
      .def_readonly("required", &KI::required, "whether a scenario must give it")
      .def("__repr__", [](const KI& k) { return "<KeyInfo " + k.path + " [" + k.unit + "]>"; });
  m.def("scenario_keys", &io::scenario_keys, "Every key a scenario file may hold.");
  m.def("format_key_table", &io::format_key_table, py::arg("markdown") = false, "The key table as aligned text, or as Markdown (config/README.md's table).");
}

void bind_log_layout(py::module_& m) {
  py::tuple names(kLogColumns), units(kLogColumns);
  for (int i = 0; i < kLogColumns; ++i) {
    names[py::size_t(i)] = py::str(kLogColumnNames[std::size_t(i)]);
    units[py::size_t(i)] = py::str(kLogColumnUnits[std::size_t(i)]);
  }
  m.attr("log_column_names") = names;
  m.attr("log_column_units") = units;
  m.attr("log_columns") = py::int_(kLogColumns);
}

// An adaptive run, period by period: the sensitivity G its tuner used and
// the plant's G_cl at the same input (closed_loop_sensitivity.hpp). G of
// period k is the source's G read after step k + 1 (the direct model's
// Jacobian at period k's input), G_cl at period k's start.
py::dict sensitivity_trace(const ScenarioConfig& sc, const std::string& type, S h) {
  ScenarioRun<S> run(sc, type);
  const SimulationParams<S> sp = sc.simulation_params<S>();
  if (!sp.sensors.ideal())
    throw std::invalid_argument("sensitivity_trace: sensors: expected the ideal loop (no noise, delay, "
                                "quantisation or dropout): G_cl is of the true state");
  if (run.plant().params().actuator.active())
    throw std::invalid_argument("sensitivity_trace: plant.actuator: expected no motor model (the wheel loop's "
                                "torque applied as it is)");
  const Controller<S>* c = &run.controller();
  while (const auto* w = dynamic_cast<const ControllerWrapper<S>*>(c)) c = &w->inner();
  using Nn = AdaptiveBacksteppingController<S, DirectModel<S>>;
  using Exact = AdaptiveBacksteppingController<S, KinematicSensitivity<S>>;
  const auto* nn = dynamic_cast<const Nn*>(c);
  const auto* exact = dynamic_cast<const Exact*>(c);
  if (!nn && !exact)
    throw std::invalid_argument("sensitivity_trace: controller '" + type + "': expected adaptive-nn or adaptive-exact");
  const BacksteppingCore<S>& core = nn ? nn->core() : exact->core();
  if (core.params().physical.enabled)
    throw std::invalid_argument("sensitivity_trace: controller.limits.physical: expected off (its clip is not "
                                "in G_cl)");
  const auto learned = [&](S dt) { return nn ? nn->source().sensitivity(dt) : exact->source().sensitivity(dt); };
  Simulation<S>& sim = run.simulation();
  const S T = sp.control_period;
  const std::size_t n = std::size_t(std::max<long>(sp.periods() - 1, 0));
  py::array_t<S> t{py::ssize_t(n)}, G(std::vector<py::ssize_t>{py::ssize_t(n), 3, 2}),
      G_cl(std::vector<py::ssize_t>{py::ssize_t(n), 3, 2});
  auto tt = t.mutable_unchecked<1>();
  auto g = G.mutable_unchecked<3>();
  auto gc = G_cl.mutable_unchecked<3>();
  Mat32<S> pending = Mat32<S>::Zero();
  long faults = 0;
  for (std::size_t k = 0; !sim.done(); ++k) {
    const PlantState<S> x = sim.state();
    const WheelPd<S> pd = core.wheel_pd();  // before the period's step
    sim.step();
    if (k > 0 && k - 1 < n) {  // the source's G of period k - 1
      const Mat32<S> Gk = learned(T);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 2; ++j) g(k - 1, i, j) = Gk(i, j), gc(k - 1, i, j) = pending(i, j);
    }
    if (k < n) {
      const LogRow<S>& row = sim.log().back();
      tt(k) = row.t;
      if (is_fault(closed_loop_sensitivity(run.plant(), pd, core.params().geometry, x, V2(row.v_c, row.omega_c),
                                           row.t, T, sp.substeps, h, pending)))
        ++faults;
    }
  }
  py::dict out;
  out["t"] = t;
  out["learned"] = G;
  out["closed_loop"] = G_cl;
  out["kinematic"] = Mat32<S>(kinematic_sensitivity<S>(T));
  out["faults"] = faults;
  return out;
}

}  // namespace

void bind_scenario(py::module_& m) {
  bind_errors(m);
  bind_config(m);
  bind_run<double>(m, "ScenarioRun", "double");  // ScenarioRunFloat: bind_run_float.cpp
  bind_log_layout(m);
  m.def("sensitivity_trace", &sensitivity_trace, py::arg("config"), py::arg("controller") = "adaptive-nn",
        py::arg("h") = 1e-3,
        "An adaptive controller's run, period by period: the sensitivity G = T_e dDq/d[v_c, w_c] its tuner used "
        "(adaptive-nn: the direct model's Jacobian; adaptive-exact: the kinematic G) and the plant's own G_cl "
        "at the same state and command, by central differences (step h) of one period through a copy of the "
        "wheel loop and the plant. Returns a dict: t (n,), learned and closed_loop (n, 3, 2), kinematic (3, 2), "
        "faults (periods whose differences faulted). The ideal loop only: ValueError names the key otherwise.");
}

}  // namespace backstep::python
