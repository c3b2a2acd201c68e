// The peers of the back-stepping controllers: Regulated Pure Pursuit (its
// settings, its geometry, its controller) and the NMPC's settings and wheel
// loop (the NMPC itself is Python: backstep/nmpc.py).
#include <memory>
#include <string>

#include "backstep/external_command.hpp"
#include "backstep/nmpc_settings.hpp"
#include "backstep/pure_pursuit.hpp"
#include "backstep/scenario.hpp"
#include "common.hpp"

namespace backstep::python {
namespace {

using S = double;
using V2 = Vec2<S>;

void bind_pure_pursuit(py::module_& m) {
  using P = PurePursuitParams<S>;
  py::class_<P>(m, "PurePursuitParams", "The law of pure-pursuit (controller.pure_pursuit): lookahead, regulation, "
                                        "approach, rotate-to-heading, timing term, path window.")
      .def(py::init<>())
      .def_readwrite("lookahead_time", &P::lookahead_time, "t_L [s]: L = |v| t_L, clamped")
      .def_readwrite("min_lookahead_distance", &P::min_lookahead_distance, "L_min [m]")
      .def_readwrite("max_lookahead_distance", &P::max_lookahead_distance, "L_max [m]")
      .def_readwrite("regulation_min_radius", &P::regulation_min_radius, "R_min [m] (0 = no curvature regulation)")
      .def_readwrite("regulation_min_speed", &P::regulation_min_speed, "[m/s]")
      .def_readwrite("approach_distance", &P::approach_distance, "d_app [m] (0 = no approach slow-down)")
      .def_readwrite("approach_min_speed", &P::approach_min_speed, "[m/s]")
      .def_readwrite("goal_tolerance", &P::goal_tolerance, "[m]: stop this close to the end")
      .def_readwrite("rotate_to_heading", &P::rotate_to_heading, "turn on the spot first when the path is far off the heading")
      .def_readwrite("rotate_min_angle", &P::rotate_min_angle, "[rad]")
      .def_readwrite("rotate_speed", &P::rotate_speed, "[rad/s]")
      .def_readwrite("along_track_gain", &P::along_track_gain, "k_s [1/s] (0 = a pure path follower)")
      .def_readwrite("path_horizon", &P::path_horizon, "[s] of the reference sampled ahead")
      .def_readwrite("path_samples", &P::path_samples, "grid points of the path window")
      .def("validate", [](const P& p) { check(p.validate()); }, "Raise ValueError naming the key of a value out of range.");

  m.def("lookahead_distance", &lookahead_distance<S>, py::arg("speed"), py::arg("params"),
        "L = clamp(|v| t_L, L_min, L_max).");
  m.def("pure_pursuit_curvature", &pure_pursuit_curvature<S>, py::arg("carrot"),
        "kappa = 2 y / (x^2 + y^2) of the carrot in the robot frame (0 closer than 1 mm).");
  m.def("circle_segment_exit", &circle_segment_exit<S>, py::arg("centre"), py::arg("inside"), py::arg("outside"),
        py::arg("radius"), "Where the circle about centre leaves the segment inside -> outside.");
  m.def("curvature_regulated_speed", &curvature_regulated_speed<S>, py::arg("speed"), py::arg("curvature"),
        py::arg("min_radius"), "speed * R / R_min on arcs tighter than R_min.");

  using PS = PursuitState<S>;
  py::class_<PS>(m, "PursuitState", "What the last step of pure-pursuit decided.")
      .def_readonly("carrot", &PS::carrot, "the lookahead point in the robot frame [m]")
      .def_readonly("lookahead", &PS::lookahead, "L [m]")
      .def_readonly("curvature", &PS::curvature, "kappa [1/m]")
      .def_readonly("speed", &PS::speed, "|v_c| before the limits [m/s]")
      .def_readonly("direction", &PS::direction, "+1 forwards, -1 backwards")
      .def_readonly("closest", &PS::closest, "index of the closest path point (0: the reference now)")
      .def_readonly("path_ends", &PS::path_ends, "the reference stops or reverses within the window")
      .def_readonly("rotating", &PS::rotating, "turning on the spot towards the carrot")
      .def_readonly("stopped", &PS::stopped, "within the goal tolerance of the end");

  py::class_<PurePursuitController<S>, Controller<S>>(
      m, "PurePursuitController",
      "Regulated Pure Pursuit into the back-stepping baseline's limits and wheel loop (\"pure-pursuit\"). Build "
      "one with make_controller(scenario, 'pure-pursuit').")
      .def_property_readonly("pursuit_state", &PurePursuitController<S>::pursuit_state, "PursuitState of the last step")
      .def_property_readonly("params", &PurePursuitController<S>::params, "its PurePursuitParams")
      .def_property_readonly("clock", &PurePursuitController<S>::clock, "the sum of its valid steps' dt [s]");
}

void bind_nmpc_side(py::module_& m) {
  using N = NmpcSettings;
  py::class_<N>(m, "NmpcSettings", "Horizon, weights and solver of the Python NMPC (controller.nmpc).")
      .def(py::init<>())
      .def_readwrite("horizon", &N::horizon, "N steps")
      .def_readwrite("step", &N::step, "h [s]: model step and re-solve interval")
      .def_readwrite("position_weight", &N::position_weight, "q_p [1/(m^2 s)]")
      .def_readwrite("heading_weight", &N::heading_weight, "q_theta [1/s]")
      .def_readwrite("speed_weight", &N::speed_weight, "r_v [s/m^2]")
      .def_readwrite("turn_rate_weight", &N::turn_rate_weight, "r_omega [s/rad^2]")
      .def_readwrite("acceleration_weight", &N::acceleration_weight, "r_a [s^3/m^2]")
      .def_readwrite("angular_acceleration_weight", &N::angular_acceleration_weight, "r_alpha [s^3/rad^2]")
      .def_readwrite("terminal_weight", &N::terminal_weight, "w_N [s]")
      .def_readwrite("max_iterations", &N::max_iterations, "IPOPT max_iter")
      .def_readwrite("tolerance", &N::tolerance, "IPOPT tol")
      .def_readwrite("warm_start", &N::warm_start, "start each solve from the last solution, shifted")
      .def("periods_per_solve", &N::periods_per_solve, py::arg("control_period"),
           "Control periods per solve; 0 when step is not a whole number of them.")
      .def("validate", [](const N& n) { check(n.validate()); }, "Raise ValueError naming the key of a value out of range.");

  m.def("external_command_types", &external_command_types,
        "Controllers whose command a driver sets each period (nmpc: backstep.simulate runs it).");

  py::class_<ExternalCommandController<S>, Controller<S>>(
      m, "ExternalCommandController",
      "The limits and wheel loop of a controller whose kinematic law runs outside the step (\"nmpc\"): "
      "set_command(), then step().")
      .def(py::init([](const BacksteppingParams<S>& loop, const std::string& name) {
             if (name != "nmpc") throw py::value_error("name = " + name + ": expected 'nmpc'");
             return std::make_unique<ExternalCommandController<S>>(loop, "nmpc");
           }),
           py::arg_v("loop", BacksteppingParams<S>{}, "BacksteppingParams()"), py::arg("name") = "nmpc")
      .def("set_command", &ExternalCommandController<S>::set_command, py::arg("command"), py::arg("held") = false,
           "[v_c, omega_c] for the following steps; held: the planner failed and this is the last one again.")
      .def_property_readonly("command", &ExternalCommandController<S>::command, "the [v_c, omega_c] it follows")
      .def_property_readonly("held", &ExternalCommandController<S>::held, "True while the planner failed and the last command is held");
}

}  // namespace

void bind_peers(py::module_& m) {
  bind_pure_pursuit(m);
  bind_nmpc_side(m);
  auto cc = py::reinterpret_borrow<py::class_<ControllerConfig>>(m.attr("ControllerConfig"));
  cc.def_readwrite("pure_pursuit", &ControllerConfig::pure_pursuit, "the law of pure-pursuit (controller.pure_pursuit)")
      .def_readwrite("nmpc", &ControllerConfig::nmpc, "horizon, weights and solver of nmpc (controller.nmpc)");
}

}  // namespace backstep::python
