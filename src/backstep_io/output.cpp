#include "backstep_io/output.hpp"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace backstep::io {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const noexcept { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

[[noreturn]] void io_failure(const std::string& path, int err) {
  throw std::runtime_error("cannot write " + path + ": " + std::strerror(err));
}

File open_for_writing(const std::string& path) {
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) io_failure(path, errno);
  return f;
}

/// Flush, close and check: a full disk shows up here, not as a short file.
void close_checked(File f, const std::string& path) {
  errno = 0;
  const bool bad = std::ferror(f.get()) != 0;
  if (std::fclose(f.release()) != 0 || bad) io_failure(path, errno ? errno : EIO);
}

/// %.17g for double, %.9g for float: the shortest precision that always
/// round-trips. std::to_chars with an explicit precision prints exactly what
/// printf would, without the locale and several times faster.
template <class Scalar>
constexpr int kRoundTripDigits = std::is_same_v<Scalar, float> ? 9 : 17;

/// `extra` columns (row-major, log.size() x extra_names.size()) follow the core's.
template <class Scalar>
void write_log(const std::string& path, const std::vector<LogRow<Scalar>>& log,
               const std::vector<std::string>& extra_names = {}, const double* extra = nullptr) {
  File f = open_for_writing(path);
  std::string header;
  for (int i = 0; i < kLogColumns; ++i) {
    if (i) header += ',';
    header += kLogColumnNames[std::size_t(i)];
  }
  for (const std::string& name : extra_names) header += ',' + name;
  header += '\n';
  if (std::fwrite(header.data(), 1, header.size(), f.get()) != header.size()) io_failure(path, errno);

  // Rows are formatted into one buffer and written in large blocks.
  constexpr std::size_t kBlock = 1 << 20;
  const std::size_t n_extra = extra ? extra_names.size() : 0;
  const std::size_t max_row = (std::size_t(kLogColumns) + n_extra) * 32;
  std::unique_ptr<char[]> buf(new char[kBlock + max_row]);
  std::size_t used = 0;
  for (std::size_t k = 0; k < log.size(); ++k) {
    const Scalar* v = &log[k].t;  // LogRow is densely packed (simulation.hpp asserts it)
    char* p = buf.get() + used;
    char* const end = buf.get() + kBlock + max_row;
    for (int i = 0; i < kLogColumns; ++i) {
      if (i) *p++ = ',';
      const auto r = std::to_chars(p, end, v[i], std::chars_format::general, kRoundTripDigits<Scalar>);
      p = r.ptr;
    }
    for (std::size_t j = 0; j < n_extra; ++j) {
      *p++ = ',';
      p = std::to_chars(p, end, extra[k * n_extra + j], std::chars_format::general, kRoundTripDigits<double>).ptr;
    }
    *p++ = '\n';
    used = std::size_t(p - buf.get());
    if (used >= kBlock) {
      if (std::fwrite(buf.get(), 1, used, f.get()) != used) io_failure(path, errno);
      used = 0;
    }
  }
  if (used && std::fwrite(buf.get(), 1, used, f.get()) != used) io_failure(path, errno);
  close_checked(std::move(f), path);
}

nlohmann::ordered_json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

}  // namespace

void write_log_csv(const std::string& path, const std::vector<LogRow<double>>& log) { write_log(path, log); }
void write_log_csv(const std::string& path, const std::vector<LogRow<float>>& log) { write_log(path, log); }
void write_log_csv(const std::string& path, const std::vector<LogRow<double>>& log,
                   const std::vector<std::string>& extra_names, const double* extra) {
  write_log(path, log, extra_names, extra);
}

std::vector<MetricField> metric_fields(const Metrics& m) {
  return {
      {"position_iae_m_s", m.position_iae, false},
      {"position_ise_m2_s", m.position_ise, false},
      {"position_rms_m", m.position_rms, false},
      {"position_max_m", m.position_max, false},
      {"position_steady_state_rms_m", m.position_steady_rms, false},
      {"position_steady_state_max_m", m.position_steady_max, false},
      {"heading_iae_rad_s", m.heading_iae, false},
      {"heading_ise_rad2_s", m.heading_ise, false},
      {"heading_rms_rad", m.heading_rms, false},
      {"heading_max_rad", m.heading_max, false},
      {"heading_steady_state_rms_rad", m.heading_steady_rms, false},
      {"reach_time_s", m.reach_time, false},  // null: the error never settled
      {"reach_threshold_m", m.reach_threshold, false},
      {"angular_acceleration_integral_rad2_s3", m.angular_accel_integral, false},
      {"linear_acceleration_integral_m2_s3", m.linear_accel_integral, false},
      {"omega_command_total_variation_rad_s", m.omega_command_variation, false},
      {"control_effort_n2m2_s", m.effort, false},
      {"torque_max_n_m", m.torque_max, false},
      {"saturated_fraction", m.saturated_fraction, false},
      {"duration_s", m.duration, false},
      {"samples", double(m.samples), true},
  };
}

std::string metrics_to_json(const Metrics& m, const RunInfo& info, int indent) {
  using json = nlohmann::ordered_json;
  json metrics;
  for (const MetricField& f : metric_fields(m))
    metrics[f.key] = f.integer ? json(static_cast<long>(f.value)) : number_or_null(f.value);

  json j;
  j["scenario"] = info.scenario;
  j["controller"] = info.controller;
  j["scalar"] = info.scalar;
  j["control_period_s"] = number_or_null(info.control_period);
  j["metrics"] = std::move(metrics);
  j["faults"] = info.faults;
  // Invalid UTF-8 in a scenario name is replaced rather than thrown on.
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

void write_metrics_json(const std::string& path, const Metrics& m, const RunInfo& info) {
  const std::string text = metrics_to_json(m, info) + "\n";
  File f = open_for_writing(path);
  if (std::fwrite(text.data(), 1, text.size(), f.get()) != text.size()) io_failure(path, errno);
  close_checked(std::move(f), path);
}

}  // namespace backstep::io
