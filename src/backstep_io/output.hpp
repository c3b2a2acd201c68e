// Floor 6 (the edge): a run's results on disk. log.csv (one row per control
// period, the columns of backstep::kLogColumnNames) and metrics.json
// (self-explaining keys with their units). Not real-time code. The JSON
// library stays private to output.cpp.
#pragma once

#include <string>
#include <vector>

#include "backstep/metrics.hpp"
#include "backstep/simulation.hpp"

namespace backstep::io {

/// Write the log as CSV: the header is kLogColumnNames joined by commas,
/// then one row per period. Doubles are written as printf's %.17g and
/// floats as %.9g, so every value reads back bit-exact. Buffered, formatted
/// with std::to_chars: about 1.5 s per 10⁶ rows (450 MB). Throws
/// std::runtime_error when the file cannot be written.
void write_log_csv(const std::string& path, const std::vector<LogRow<double>>& log);
/// The same for a float run's log (values as %.9g).
void write_log_csv(const std::string& path, const std::vector<LogRow<float>>& log);
/// The same with more columns after the core's: `extra_names` and, row-major,
/// log.size() x extra_names.size() values at `extra` (a physics engine's slip,
/// pitch, contact forces).
void write_log_csv(const std::string& path, const std::vector<LogRow<double>>& log,
                   const std::vector<std::string>& extra_names, const double* extra);

/// What the metrics are of.
struct RunInfo {
  std::string scenario;          ///< ScenarioConfig::name
  std::string controller;        ///< the controller's name ("fixed", ...)
  std::string scalar = "double"; ///< "double" or "float"
  double control_period = 0;     ///< T [s]
  long faults = 0;               ///< periods whose controller step faulted
};

/// One metric as metrics.json names it ("position_iae_m_s", ...) and its value.
struct MetricField {
  const char* key;   ///< the JSON key, with its unit ("position_iae_m_s")
  double value;      ///< non-finite: null in JSON
  bool integer;      ///< written as an integer ("samples")
};

/// Every metric of `m` in metrics.json's order, with its key: what
/// metrics_to_json writes and simulate_batch's columns are named by.
std::vector<MetricField> metric_fields(const Metrics& m);

/// The metrics as JSON text: `{"scenario": ..., "controller": ..., "scalar": ...,`
/// `"control_period_s": ..., "metrics": {"position_iae_m_s": ..., ...,`
/// `"reach_time_s": null if never, ...}, "faults": N}`. Non-finite values are
/// null. `indent` < 0: one line.
std::string metrics_to_json(const Metrics& m, const RunInfo& info, int indent = 2);

/// metrics_to_json() into a file (with a final newline). Throws
/// std::runtime_error when the file cannot be written.
void write_metrics_json(const std::string& path, const Metrics& m, const RunInfo& info);

}  // namespace backstep::io
