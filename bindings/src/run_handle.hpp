// ScenarioRun for Python: a scenario built for one controller, its log
// exposed as a read-only numpy view of the run's own buffer. A header so the
// double and float instantiations compile in two translation units.
#pragma once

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
