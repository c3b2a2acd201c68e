// Floor 1: the comparison's metrics (docs/theory.md section 12, paper section VI),
// accumulated one control period at a time so that they need no log and no
// allocation (a firmware loop can keep them too).
//
// Integrals use the rectangle rule over the control period T: the commands
// are held over [t_k, t_k + T), so sample k stands for that interval.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

namespace backstep {

/// One period's worth of what the metrics need.
template <class Scalar>
struct MetricsSample {
  Scalar t;            ///< [s]
  Scalar e_x;          ///< tracking error along the robot's heading [m]
  Scalar e_y;          ///< tracking error across it [m]
  Scalar e_theta;      ///< heading error [rad]
  Scalar v;            ///< measured forward speed [m/s]
  Scalar omega;        ///< measured yaw rate [rad/s]
  Scalar omega_c;      ///< commanded ω
  Scalar tau_r;        ///< applied right-wheel torque [N m]
  Scalar tau_l;        ///< applied left-wheel torque [N m]
  bool saturated;      ///< a torque was at its limit this period
};

/// The metrics of one run. NaN reach time means the error never settled.
struct Metrics {
  double duration = 0;              ///< [s] simulated
  double position_iae = 0;          ///< ∫ e_pos dt [m s]
  double position_ise = 0;          ///< ∫ e_pos² dt [m² s]
  double position_rms = 0;          ///< [m]
  double position_max = 0;          ///< [m]
  double position_steady_rms = 0;   ///< RMS over the last 20 % [m]
  double position_steady_max = 0;   ///< max over the last 20 % [m] (a sweep's success criterion)
  double heading_iae = 0;           ///< ∫ |e_θ| dt [rad s]
  double heading_ise = 0;           ///< [rad² s]
  double heading_rms = 0;           ///< [rad]
  double heading_max = 0;           ///< [rad]
  double heading_steady_rms = 0;    ///< [rad]
  double reach_time = std::numeric_limits<double>::quiet_NaN();  ///< [s] e_pos < threshold from then on
  double reach_threshold = 0.05;    ///< [m]
  double angular_accel_integral = 0;  ///< ∫ ω̇² dt [rad² / s³]
  double linear_accel_integral = 0;   ///< ∫ v̇² dt [m² / s³]
  double omega_command_variation = 0; ///< Σ |Δω_c| [rad/s]
  double effort = 0;                ///< ∫ (τ_R² + τ_L²) dt [N² m² s]
  double torque_max = 0;            ///< max |τ| [N m]
  double saturated_fraction = 0;    ///< of periods with a saturated wheel
  long samples = 0;                 ///< control periods accumulated
};

/// Streaming accumulator. `steady_start` is the time from which the
/// steady-state RMS and max are taken (0.8 × the run's duration by default).
template <class Scalar>
class MetricsAccumulator {
 public:
  /// For a run of the given duration [s] sampled every period [s]; reach_threshold [m] as Metrics'.
  MetricsAccumulator(double period, double duration, double reach_threshold = 0.05)
      : T_(period), steady_start_(0.8 * duration) {
    m_.reach_threshold = reach_threshold;
  }

  /// Real-time safe.
  void add(const MetricsSample<Scalar>& s) noexcept {
    const double ep = std::hypot(double(s.e_x), double(s.e_y));
    const double eh = std::abs(double(s.e_theta));
    m_.position_iae += ep * T_;
    m_.position_ise += ep * ep * T_;
    m_.position_max = std::max(m_.position_max, ep);
    m_.heading_iae += eh * T_;
    m_.heading_ise += eh * eh * T_;
    m_.heading_max = std::max(m_.heading_max, eh);
    if (double(s.t) >= steady_from()) {
      steady_pos_ += ep * ep;
      m_.position_steady_max = std::max(m_.position_steady_max, ep);
      steady_head_ += eh * eh;
      ++steady_n_;
    }
    if (!(ep < m_.reach_threshold)) {
      above_ = true;
      last_above_t_ = double(s.t);
    }
    if (m_.samples > 0) {
      const double w_dot = (double(s.omega) - last_omega_) / T_;
      const double v_dot = (double(s.v) - last_v_) / T_;
      m_.angular_accel_integral += w_dot * w_dot * T_;
      m_.linear_accel_integral += v_dot * v_dot * T_;
      m_.omega_command_variation += std::abs(double(s.omega_c) - last_omega_c_);
    }
    last_omega_ = double(s.omega);
    last_v_ = double(s.v);
    last_omega_c_ = double(s.omega_c);
    const double tr = double(s.tau_r), tl = double(s.tau_l);
    m_.effort += (tr * tr + tl * tl) * T_;
    m_.torque_max = std::max({m_.torque_max, std::abs(tr), std::abs(tl)});
    saturated_ += s.saturated ? 1 : 0;
    first_t_ = m_.samples == 0 ? double(s.t) : first_t_;
    last_t_ = double(s.t);
    ++m_.samples;
  }

  /// The running sums add() updates. A mirror of add() elsewhere (the
  /// batch kernel's, one run per SIMD lane, operation for operation) hands
  /// its sums back with restore(), and result() then finishes them alike.
  struct Sums {
    Metrics metrics;  ///< the fields add() sums, maxima, samples (the rest result() fills)
    double steady_pos = 0;   ///< Σ e_pos² over the steady window
    double steady_head = 0;  ///< Σ e_θ² over the steady window
    long steady_n = 0;       ///< samples in the steady window
    long saturated = 0;      ///< samples with a saturated wheel
    bool above = false;      ///< a sample was at or above the reach threshold
    double last_above_t = 0;  ///< [s] the last sample at or above the reach threshold
    double first_t = 0;       ///< [s] the first sample's time
    double last_t = 0;        ///< [s] the last sample's time
    double last_omega = 0;    ///< the previous sample's ω
    double last_v = 0;        ///< the previous sample's v
    double last_omega_c = 0;  ///< the previous sample's ω_c
  };
  /// The sums so far.
  Sums sums() const noexcept {
    return {m_, steady_pos_, steady_head_, steady_n_, saturated_, above_, last_above_t_, first_t_, last_t_,
            last_omega_, last_v_, last_omega_c_};
  }
  /// Continue from `s` (as sums() returned it, or a mirror of add() made it).
  void restore(const Sums& s) noexcept {
    m_ = s.metrics;
    steady_pos_ = s.steady_pos, steady_head_ = s.steady_head, steady_n_ = s.steady_n, saturated_ = s.saturated;
    above_ = s.above, last_above_t_ = s.last_above_t, first_t_ = s.first_t, last_t_ = s.last_t;
    last_omega_ = s.last_omega, last_v_ = s.last_v, last_omega_c_ = s.last_omega_c;
  }
  /// The threshold add() compares a sample's time with: from it on a
  /// sample is in the steady window (0.8 × the duration, less round-off).
  double steady_from() const noexcept { return steady_start_ - 1e-9 * T_; }

  /// The metrics so far.
  Metrics result() const noexcept {
    Metrics r = m_;
    if (r.samples == 0) return r;
    const double n = double(r.samples);
    r.duration = n * T_;
    r.position_rms = std::sqrt(r.position_ise / r.duration);
    r.heading_rms = std::sqrt(r.heading_ise / r.duration);
    if (steady_n_ > 0) {
      r.position_steady_rms = std::sqrt(steady_pos_ / double(steady_n_));
      r.heading_steady_rms = std::sqrt(steady_head_ / double(steady_n_));
    }
    // Reached at the first sample after the last one above the threshold;
    // never, if that was the final sample.
    if (!above_) {
      r.reach_time = first_t_;
    } else if (last_above_t_ < last_t_) {
      r.reach_time = last_above_t_ + T_;
    }
    r.saturated_fraction = double(saturated_) / n;
    return r;
  }

 private:
  double T_, steady_start_;
  Metrics m_;
  double steady_pos_ = 0, steady_head_ = 0;
  long steady_n_ = 0, saturated_ = 0;
  bool above_ = false;
  double last_above_t_ = 0, first_t_ = 0, last_t_ = 0;
  double last_omega_ = 0, last_v_ = 0, last_omega_c_ = 0;
};

}  // namespace backstep
