// RecordedRun: the log of a closed loop that ran outside the core (a physics
// engine's, backstep.mujoco), held in the core's LogRow layout so that its
// metrics, metrics.json and log.csv come from the same code as a
// ScenarioRun's. It presents the same attributes, so backstep.simulate's
// SimulationResult wraps either.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backstep/scenario.hpp"
#include "backstep_io/output.hpp"
#include "common.hpp"

namespace backstep::python {
namespace {

using S = double;
using Rows = py::array_t<S, py::array::c_style | py::array::forcecast>;

struct RecordedRun {
  ScenarioConfig config;
  std::string controller;
  std::string engine;
  std::vector<LogRow<S>> log;
  std::vector<std::string> extra_names, extra_units;
  std::vector<S> extra;  ///< row-major, log.size() x extra_names.size()
  long faults = 0;

  long periods() const { return config.simulation_params<S>().periods(); }
  Metrics metrics(double reach_threshold = 0.05) const {
    return log_metrics(log, config.control_period, periods(), reach_threshold);
  }
};

/// A read-only (rows x columns) view of `data`, kept alive by `owner`.
py::array view(const S* data, py::ssize_t rows, py::ssize_t columns, py::ssize_t row_stride, py::handle owner) {
  py::array_t<S> a({rows, columns}, {row_stride, py::ssize_t(sizeof(S))}, data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return std::move(a);
}

std::unique_ptr<RecordedRun> make_run(const ScenarioConfig& config, const std::string& controller, const Rows& log,
                                      long faults, const std::vector<std::string>& extra_names,
                                      const std::vector<std::string>& extra_units, const std::optional<Rows>& extra,
                                      const std::string& engine) {
  if (log.ndim() != 2 || log.shape(1) != kLogColumns)
    throw py::value_error("log: expected an array of shape (rows, " + std::to_string(kLogColumns) +
                          ") in the columns of log_column_names");
  const auto rows = std::size_t(log.shape(0));
  if (long(rows) > config.simulation_params<S>().periods())
    throw py::value_error("log: " + std::to_string(rows) + " rows, more than the scenario's " +
                          std::to_string(config.simulation_params<S>().periods()) + " control periods");
  if (extra_units.size() != extra_names.size())
    throw py::value_error("extra_units: expected one unit per name of extra_columns (" +
                          std::to_string(extra_names.size()) + "), got " + std::to_string(extra_units.size()));
  const std::size_t k = extra_names.size();
  if ((k > 0 || extra) &&
      (!extra || extra->ndim() != 2 || std::size_t(extra->shape(0)) != rows || std::size_t(extra->shape(1)) != k))
    throw py::value_error("extra: expected an array of shape (" + std::to_string(rows) + ", " + std::to_string(k) +
                          "), one column per name of extra_columns");
  auto r = std::make_unique<RecordedRun>();
  r->config = config;
  r->controller = controller;
  r->engine = engine;
  r->faults = faults;
  r->extra_names = extra_names;
  r->extra_units = extra_units;
  r->log.resize(rows);
  static_assert(sizeof(LogRow<S>) == kLogColumns * sizeof(S), "LogRow must be densely packed");
  if (rows) std::copy(log.data(), log.data() + rows * kLogColumns, &r->log[0].t);
  if (k) r->extra.assign(extra->data(), extra->data() + rows * k);
  return r;
}

}  // namespace

void bind_recorded_run(py::module_& m) {
  using R = RecordedRun;
  py::class_<R>(m, "RecordedRun",
                "The log of a closed loop run outside the core (e.g. against a physics engine), with the same "
                "attributes as ScenarioRun: its metrics, metrics_json and write_log_csv are the core's. Optional "
                "extra columns follow the core's in log.csv.")
      .def(py::init(&make_run), py::arg("config"), py::arg("controller"), py::arg("log"), py::arg("faults") = 0,
           py::arg_v("extra_columns", std::vector<std::string>{}, "[]"),
           py::arg_v("extra_units", std::vector<std::string>{}, "[]"),
           py::arg("extra") = py::none(), py::arg("engine") = "",
           "Copy a (rows x log_columns) log in the columns of log_column_names (and a (rows x k) array of extra columns). "
           "Raises ValueError for a shape that does not fit.")
      .def_property_readonly("done", [](const R& r) { return long(r.log.size()) >= r.periods(); },
                             "True once every period of the scenario is logged.")
      .def_readonly("faults", &R::faults, "Controller periods that faulted.")
      .def_property_readonly("periods", &R::periods, "Control periods the scenario lasts.")
      .def_property_readonly("rows", [](const R& r) { return r.log.size(); }, "Rows logged so far.")
      .def_property_readonly("config", [](const R& r) { return r.config; }, "A copy of the scenario it ran.")
      .def_property_readonly("scenario", [](const R& r) { return r.config.name; }, "The scenario's name.")
      .def_readonly("controller", &R::controller, "The controller's name.")
      .def_readonly("engine", &R::engine, "what the loop ran against (e.g. 'mujoco 4.0.1')")
      .def_property_readonly("scalar", [](const R&) { return std::string("double"); }, "Always 'double'.")
      .def_property_readonly(
          "log",
          [](py::object self) {
            const R& r = self.cast<const R&>();
            return view(r.log.empty() ? nullptr : &r.log[0].t, py::ssize_t(r.log.size()), kLogColumns,
                        py::ssize_t(sizeof(LogRow<S>)), self);
          },
          "The log: a read-only (rows x log_columns) array, columns log_column_names.")
      .def_readonly("extra_columns", &R::extra_names, "Names of the columns after the core's.")
      .def_readonly("extra_units", &R::extra_units, "Units of those columns.")
      .def_property_readonly(
          "extra_log",
          [](py::object self) {
            const R& r = self.cast<const R&>();
            const auto k = py::ssize_t(r.extra_names.size());
            return view(r.extra.data(), py::ssize_t(r.log.size()), k, py::ssize_t(sizeof(S)) * k, self);
          },
          "The extra columns: a read-only (rows x len(extra_columns)) array.")
      .def("metrics", &R::metrics, py::arg("reach_threshold") = 0.05, "The metrics of the log (the core's).")
      .def(
          "metrics_json",
          [](const R& r, int indent) {
            io::RunInfo info;
            info.scenario = r.config.name;
            info.controller = r.controller;
            info.control_period = r.config.control_period;
            info.faults = r.faults;
            return io::metrics_to_json(r.metrics(), info, indent);
          },
          py::arg("indent") = -1, "The metrics as the CLI's metrics.json text.")
      .def(
          "write_log_csv",
          [](const R& r, const std::filesystem::path& path) {
            io::write_log_csv(path.string(), r.log, r.extra_names, r.extra.empty() ? nullptr : r.extra.data());
          },
          py::arg("path"), "The log as the CLI's log.csv, the extra columns after the core's.")
      .def("__repr__", [](const R& r) {
        return "<RecordedRun '" + r.config.name + "' / " + r.controller + (r.engine.empty() ? "" : " on " + r.engine) +
               ": " + std::to_string(r.log.size()) + " of " + std::to_string(r.periods()) + " periods>";
      });
}

}  // namespace backstep::python
