// ScenarioRun for Python: a scenario built for one controller, its log
// exposed as a read-only numpy view of the run's own buffer. A header so the
// double and float instantiations compile in two translation units.
#pragma once

#include <exception>
#include <filesystem>
#include <memory>
#include <string>

#include "backstep/scenario.hpp"
#include "backstep_io/output.hpp"
#include "common.hpp"

namespace backstep::python {

/// A scenario built and run: owns the config, the ScenarioRun (trajectory,
/// plant, controller, simulation) and so the log buffer the numpy views
/// share. Never moves once made (pybind11 holds it by unique_ptr), so the
/// log's memory stays where the views point.
template <class Scalar>
struct RunHandle {
  ScenarioConfig config;
  std::unique_ptr<ScenarioRun<Scalar>> run;
  std::string controller;
};

/// The ExternalCommandController of a run, or ValueError naming `what`.
template <class Scalar>
ExternalCommandController<Scalar>& external_command(RunHandle<Scalar>& h, const char* what) {
  ExternalCommandController<Scalar>* c = external_command_of(h.run->controller());
  if (!c)
    throw py::value_error(std::string(what) + ": the controller is " + h.controller +
                          ", not one whose command comes from outside (external_command_types())");
  return *c;
}

/// A Python callable as the planner of an external-command controller:
/// plan(ref, measured) -> [v_c, omega_c] or None (hold). Called with the GIL
/// held; an exception is kept (every later period holds) and rethrown by
/// rethrow() once the run is over, never through the noexcept step.
template <class Scalar>
class PythonCommandSource final : public CommandSource<Scalar> {
 public:
  explicit PythonCommandSource(py::object plan) : plan_(std::move(plan)) {}

  bool plan(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured,
            Vec2<Scalar>& command) noexcept override {
    if (error_) return false;
    try {
      const ReferenceSample<double> r{ref.pose.template cast<double>(), double(ref.v), double(ref.omega),
                                      double(ref.v_dot), double(ref.omega_dot)};
      const py::object out = plan_(r, Vec5<double>(measured.template cast<double>()));
      if (out.is_none()) return false;
      command = out.cast<Vec2<double>>().template cast<Scalar>();
      return true;
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
  }

  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  py::object plan_;
  std::exception_ptr error_;
};

template <class Scalar>
py::array log_view(py::object self) {
  auto& h = self.cast<RunHandle<Scalar>&>();
  const auto& log = h.run->simulation().log();
  const auto rows = py::ssize_t(log.size());
  py::array_t<Scalar> a({rows, py::ssize_t(kLogColumns)},
                        {py::ssize_t(sizeof(LogRow<Scalar>)), py::ssize_t(sizeof(Scalar))},
                        reinterpret_cast<const Scalar*>(log.data()), self);
  // A view into the run's own buffer: read-only, so no one edits the log.
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return std::move(a);
}

template <class Scalar>
void bind_run(py::module_& m, const char* name, const char* scalar) {
  using H = RunHandle<Scalar>;
  const std::string scalar_name = scalar;
  py::class_<H>(m, name,
                (std::string("A scenario built for one controller, in ") + scalar +
                 ": run() it (the GIL is released), then read its log (a read-only N x 31 view of the run's own "
                 "buffer) and metrics.")
                    .c_str())
      .def(py::init([](const ScenarioConfig& config, const std::string& controller) {
             auto h = std::make_unique<H>();
             h->config = config;
             {
               py::gil_scoped_release release;
               h->run = std::make_unique<ScenarioRun<Scalar>>(h->config, controller);
             }
             h->controller = h->run->controller().name();
             return h;
           }),
           py::arg("config"), py::arg("controller") = "",
           "Build the trajectory, plant, controller (default: config.controller.type) and simulation; allocates the "
           "log. Raises ValueError for an unknown controller or an invalid parameter.")
      .def(
          "run",
          [](H& h) {
            py::gil_scoped_release release;
            return h.run->simulation().run();
          },
          "Run to the end (GIL released). Returns the number of faulted control periods.")
      .def("step", [](H& h) { return h.run->simulation().step(); }, "One control period; returns its Status.")
      .def(
          "set_command",
          [](H& h, const Vec2<Scalar>& command, bool held) {
            external_command(h, "set_command").set_command(command, held);
          },
          py::arg("command"), py::arg("held") = false,
          "For an external-command controller (nmpc): the [v_c, omega_c] the next steps feed the limits and wheel "
          "loop; held marks it as the last command again (the planner failed: Status.command_held).")
      .def(
          "drive",
          [](H& h, py::object plan) {
            ExternalCommandController<Scalar>& c = external_command(h, "drive");
            PythonCommandSource<Scalar> source(std::move(plan));
            c.set_source(&source);
            const long faults = h.run->simulation().run();  // the GIL stays held: plan() is Python
            c.set_source(nullptr);
            source.rethrow();
            return faults;
          },
          py::arg("plan"),
          "Run to the end (an external-command controller: nmpc) with plan(ref, measured_state) called at every "
          "period for the command: what the controller measured (sensors, delay, latency compensation applied), "
          "the reference sample now; it returns [v_c, omega_c], or None to hold the last one (Status.command_held). "
          "An exception in plan holds the command for the rest of the run and is raised at its end. Returns the "
          "number of faulted periods.")
      .def(
          "reference",
          [](const H& h, double t) {
            const ReferenceSample<Scalar> r = h.run->trajectory().sample(Scalar(t));
            return ReferenceSample<double>{r.pose.template cast<double>(), double(r.v), double(r.omega),
                                           double(r.v_dot), double(r.omega_dot)};
          },
          py::arg("t"),
          "The run's reference at time t [s] (its own trajectory).")
      .def_property_readonly(
          "time",
          [](const H& h) {
            const auto& sim = h.run->simulation();
            return Scalar(double(sim.log().size()) * double(sim.params().control_period));
          },
          "t of the next step [s] (rows x T, as the loop computes it)")
      .def("reset", [](H& h) { h.run->simulation().reset(); },
           "Back to t = 0; the log is cleared in place (views taken earlier see the new run).")
      .def_property_readonly("done", [](const H& h) { return h.run->simulation().done(); },
                             "True when every period has run")
      .def_property_readonly("faults", [](const H& h) { return h.run->simulation().faults(); },
                             "periods whose controller step faulted so far")
      .def_property_readonly("periods", [](const H& h) { return h.run->simulation().params().periods(); },
                             "the number of control periods of the whole run")
      .def_property_readonly("rows", [](const H& h) { return h.run->simulation().log().size(); },
                             "rows logged so far (periods run)")
      .def_property_readonly("state", [](const H& h) { return Vec5<Scalar>(h.run->simulation().state()); },
                             "[x, y, theta, v, omega] now")
      .def_property_readonly("config", [](const H& h) { return h.config; }, "A copy of the scenario it was built from.")
      .def_property_readonly("scenario", [](const H& h) { return h.config.name; },
                             "the scenario's name")
      .def_property_readonly("controller", [](const H& h) { return h.controller; },
                             "the controller type it runs")
      .def_property_readonly("scalar", [scalar_name](const H&) { return scalar_name; },
                             "\"double\" or \"float\"")
      .def_property_readonly("log", &log_view<Scalar>,
                             "The log so far: a read-only (rows x 31) array viewing the run's buffer, columns "
                             "log_column_names.")
      .def(
          "metrics", [](const H& h, double reach_threshold) { return h.run->simulation().metrics(reach_threshold); },
          py::arg("reach_threshold") = 0.05, "The metrics of what has run so far.")
      .def(
          "metrics_json",
          [scalar_name](const H& h, int indent) {
            io::RunInfo info;
            info.scenario = h.config.name;
            info.controller = h.controller;
            info.scalar = scalar_name;
            info.control_period = h.config.control_period;
            info.faults = h.run->simulation().faults();
            return io::metrics_to_json(h.run->simulation().metrics(), info, indent);
          },
          py::arg("indent") = -1, "The metrics as the CLI's metrics.json text.")
      .def(
          "write_log_csv", [](const H& h, const std::filesystem::path& path) { io::write_log_csv(path.string(), h.run->simulation().log()); },
          py::arg("path"), "The log as the CLI's log.csv.")
      .def("__repr__", [](const H& h) {
        return "<ScenarioRun '" + h.config.name + "' / " + h.controller + ": " +
               std::to_string(h.run->simulation().log().size()) + " of " +
               std::to_string(h.run->simulation().params().periods()) + " periods>";
      });
}

}  // namespace backstep::python
