// simulate_batch: many runs in one call (src/backstep_batch/), the loop with
// the GIL released; the results as columns (one numpy array per metric) and,
// on request, each run's log as a read-only view of its own buffer.
#include <memory>
#include <string>
#include <vector>

#include "backstep_batch/batch_simulation.hpp"
#include "backstep_io/output.hpp"
#include "common.hpp"

namespace backstep::python {
namespace {

/// The runs of one simulate_batch call; owns the logs the views share.
struct BatchRuns {
  std::vector<batch::BatchRun> runs;
  std::vector<std::string> scenarios;
  std::string kernel;
};

py::dict metric_columns(const BatchRuns& b) {
  py::dict columns;
  const std::size_t n = b.runs.size();
  const Metrics empty{};
  const std::vector<io::MetricField> layout = io::metric_fields(n ? b.runs[0].metrics : empty);
  std::vector<py::array> arrays;
  for (const io::MetricField& f : layout) {
    py::array a = f.integer ? py::array(py::array_t<std::int64_t>(py::ssize_t(n)))
                            : py::array(py::array_t<double>(py::ssize_t(n)));
    arrays.push_back(a);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<io::MetricField> fields = io::metric_fields(b.runs[i].metrics);
    for (std::size_t k = 0; k < fields.size(); ++k) {
      if (fields[k].integer)
        static_cast<std::int64_t*>(arrays[k].mutable_data())[i] = std::int64_t(fields[k].value);
      else
        static_cast<double*>(arrays[k].mutable_data())[i] = fields[k].value;
    }
  }
  for (std::size_t k = 0; k < layout.size(); ++k) columns[layout[k].key] = arrays[k];
  py::array_t<std::int64_t> faults{static_cast<py::ssize_t>(n)};
  for (std::size_t i = 0; i < n; ++i) faults.mutable_data()[i] = b.runs[i].faults;
  columns["faults"] = faults;
  return columns;
}

py::array log_view(py::object self, std::size_t i) {
  const auto& b = self.cast<const BatchRuns&>();
  if (i >= b.runs.size()) throw py::index_error("run " + std::to_string(i) + " of " + std::to_string(b.runs.size()));
  const auto& log = b.runs[i].log;
  py::array_t<double> a({py::ssize_t(log.size()), py::ssize_t(kLogColumns)},
                        {py::ssize_t(sizeof(LogRow<double>)), py::ssize_t(sizeof(double))},
                        reinterpret_cast<const double*>(log.data()), self);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return std::move(a);
}

}  // namespace

void bind_batch(py::module_& m) {
  py::class_<BatchRuns>(m, "BatchRuns",
                        "The runs of one run_batch call (backstep.simulate_batch wraps it in a BatchResult).")
      .def("__len__", [](const BatchRuns& b) { return b.runs.size(); })
      .def("metric_columns", &metric_columns,
           "Every metric as one array (keys as simulate()'s metrics; integers for samples), plus 'faults'.")
      .def("log", &log_view, py::arg("run"),
           "Run `run`'s log: a read-only (rows x len(log_column_names())) view of its buffer (0 rows unless logs=True).")
      .def_property_readonly("batched",
                             [](const BatchRuns& b) {
                               py::array_t<bool> a(py::ssize_t(b.runs.size()));
                               for (std::size_t i = 0; i < b.runs.size(); ++i) a.mutable_data()[i] = b.runs[i].batched;
                               return a;
                             },
                             "Per run: True when the SIMD kernel ran it, False when the scalar core did.")
      .def_property_readonly("controllers",
                             [](const BatchRuns& b) {
                               std::vector<std::string> names;
                               for (const auto& r : b.runs) names.push_back(r.controller);
                               return names;
                             },
                             "Per run: the controller's name.")
      .def_readonly("scenarios", &BatchRuns::scenarios, "Per run: the scenario's name.")
      .def_readonly("kernel", &BatchRuns::kernel, "The kernel's instruction set: sse2, avx2 or avx512.");

  m.def(
      "run_batch",
      [](std::vector<ScenarioConfig> configs, const std::string& controller, bool logs, const std::string& isa) {
        auto b = std::make_unique<BatchRuns>();
        for (const ScenarioConfig& c : configs) b->scenarios.push_back(c.name);
        batch::BatchOptions options{controller, logs, isa};
        b->kernel = batch::kernel_name(isa);
        {
          py::gil_scoped_release release;
          b->runs = batch::simulate_batch(configs, options);
        }
        return b;
      },
      py::arg("configs"), py::arg("controller") = "", py::arg("logs") = false, py::arg("isa") = "",
      "Run every ScenarioConfig (GIL released): the SIMD kernel where it can, the scalar core elsewhere. "
      "Raises ValueError for an unknown controller or an invalid parameter.");
  m.def("batch_scalar_reason",
        [](const ScenarioConfig& c, const std::string& controller) -> py::object {
          const char* why = batch::scalar_reason(c, controller);
          return why ? py::object(py::str(why)) : py::object(py::none());
        },
        py::arg("config"), py::arg("controller") = "",
        "Why simulate_batch runs this scenario with the scalar core, or None when the kernel runs it.");
  m.def("batch_kernel", [](const std::string& isa) { return batch::kernel_name(isa); }, py::arg("isa") = "",
        "The batch kernel's instruction set for `isa` ('' = the best this CPU has, or $BACKSTEP_BATCH_ISA).");
  m.def("batch_kernel_lanes", [](const std::string& isa) { return batch::kernel_lanes(isa); }, py::arg("isa") = "",
        "Runs the batch kernel advances together.");
  m.def("batch_pretraining_count", &batch::pretraining_count,
        "Identification runs (adaptive-nn pre-trainings in double) done in this process, by simulate_batch, simulate and every ScenarioRun.");
  m.def("batch_clear_pretraining_cache", &batch::clear_pretraining_cache,
        "Forget the pre-trained direct models (double) the process keeps between runs.");
}

}  // namespace backstep::python
