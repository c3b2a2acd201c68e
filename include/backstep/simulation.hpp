// Floor 5: the closed loop. Trajectory → controller → plant, one control
// period at a time, into a log allocated once at construction.
//
// Row k of the log holds the true state at t_k = k T, what the controller
// measured of it (sensors.hpp: the true state itself by default) and the
// commands computed from that and applied over [t_k, t_k + T). The plant is
// integrated over that interval by `substeps` RK4 steps with the torque
// command held. The controller's errors e_x, e_y, e_θ are from the measured
// state; the metrics are from the true tracking error.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "backstep/controller.hpp"
#include "backstep/metrics.hpp"
#include "backstep/sensors.hpp"
#include "backstep/trajectory.hpp"

namespace backstep {

/// How a run is simulated: the control period, the integration, the duration, the start and the sensors.
template <class Scalar>
struct SimulationParams {
  Scalar control_period = Scalar(0.01);  ///< T [s]
  int substeps = 10;                     ///< RK4 steps per control period
  Scalar duration = Scalar(20);          ///< [s]
  PlantState<Scalar> initial_state = PlantState<Scalar>::Zero();  ///< [x, y, θ, v, ω] at t = 0
  SensorParams<Scalar> sensors;  ///< what the controller sees (default: the true state)

  /// Number of control periods (rows of the log).
  long periods() const noexcept { return long(std::llround(double(duration) / double(control_period))); }

  /// The first parameter out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("simulation.control_period", control_period)).ok()) return e;
    if (substeps < 1 || substeps > 10000)
      return {"simulation.substeps", double(substeps), "an integer in [1, 10000]"};
    if (!(e = check_positive("duration", duration)).ok()) return e;
    if (duration < control_period) return {"duration", double(duration), ">= simulation.control_period"};
    if (double(duration) / double(control_period) > 1e9)
      return {"duration", double(duration), "at most 1e9 control periods"};
    for (int i = 0; i < 5; ++i)
      if (!std::isfinite(initial_state[i])) return {"initial_pose / initial_velocity", double(initial_state[i]), "finite values"};
    return sensors.validate(control_period);
  }
};

/// One row of the log: plain Scalars in a fixed order, so the whole log is
/// one row-major N × kLogColumns array (Python views it without a copy).
template <class Scalar>
struct LogRow {
  Scalar t;        ///< t_k = k T [s]
  Scalar x;        ///< true pose at t_k [m]
  Scalar y;        ///< [m]
  Scalar theta;    ///< [rad]
  Scalar x_r;      ///< reference pose at t_k [m]
  Scalar y_r;      ///< [m]
  Scalar theta_r;  ///< [rad]
  Scalar v_r;      ///< reference speed [m/s]
  Scalar omega_r;  ///< reference yaw rate [rad/s]
  Scalar e_x;      ///< the controller's tracking error, from the pose it measured, robot frame [m]
  Scalar e_y;      ///< [m]
  Scalar e_theta;  ///< [rad]
  Scalar v;        ///< true body velocity [m/s]
  Scalar omega;    ///< [rad/s]
  Scalar v_c;      ///< commanded velocity [m/s]
  Scalar omega_c;  ///< [rad/s]
  Scalar tau_r;    ///< commanded wheel torques [N m]
  Scalar tau_l;    ///< [N m]
  Scalar k_x;      ///< the gains in use [1/s]
  Scalar k_y;      ///< [1/m²]
  Scalar k_theta;  ///< [1/m]
  Scalar e_v;      ///< velocity tracking error v_c − v_m, as the controller saw it [m/s]
  Scalar e_omega;  ///< ω_c − ω_m [rad/s]
  Scalar status;   ///< the controller's Status bits, as a number
  Scalar x_m;      ///< what the controller measured (NaN: the measurement was lost) [m]
  Scalar y_m;      ///< [m]
  Scalar theta_m;  ///< [rad]
  Scalar v_m;      ///< [m/s]
  Scalar omega_m;  ///< [rad/s]
  Scalar tau_r_applied;  ///< the motor torques applied at t_k (after lag and torque–speed limit) [N m]
  Scalar tau_l_applied;  ///< [N m]
};

/// The number of columns of a LogRow.
constexpr int kLogColumns = 31;
/// Column names, in LogRow's order, as the CSV header and Python use them.
inline constexpr std::array<const char*, kLogColumns> kLogColumnNames = {
    "t",   "x",     "y",     "theta", "x_r", "y_r",   "theta_r", "v_r",  "omega_r", "e_x",     "e_y",   "e_theta",
    "v",   "omega", "v_c",   "omega_c", "tau_r", "tau_l", "k_x",  "k_y",     "k_theta", "e_v", "e_omega", "status",
    "x_m", "y_m",   "theta_m", "v_m", "omega_m", "tau_r_applied", "tau_l_applied"};
/// SI units of each column, for CSV readers and plot labels.
inline constexpr std::array<const char*, kLogColumns> kLogColumnUnits = {
    "s", "m", "m", "rad", "m", "m", "rad", "m/s", "rad/s", "m", "m", "rad",
    "m/s", "rad/s", "m/s", "rad/s", "N m", "N m", "1/s", "1/m^2", "1/m", "m/s", "rad/s", "bits",
    "m", "m", "rad", "m/s", "rad/s", "N m", "N m"};

/// e_p of the reference against the true pose of a log row: the true
/// tracking error (with ideal sensors the controller's e_x, e_y, e_θ, bit for bit).
template <class Scalar>
Vec3<Scalar> true_tracking_error(const LogRow<Scalar>& r) noexcept {
  return tracking_error(Vec3<Scalar>(r.x_r, r.y_r, r.theta_r), Vec3<Scalar>(r.x, r.y, r.theta));
}

/// The metrics of a log of `periods` control periods of length `period`
/// (its rows so far). The one computation for the core's loop and any
/// other loop that fills LogRows (a physics engine's).
template <class Scalar>
Metrics log_metrics(const std::vector<LogRow<Scalar>>& log, double period, long periods,
                    double reach_threshold = 0.05) noexcept {
  MetricsAccumulator<Scalar> acc(period, period * double(periods), reach_threshold);
  for (const LogRow<Scalar>& r : log) {
    const Vec3<Scalar> e = true_tracking_error(r);
    acc.add({r.t, e[0], e[1], e[2], r.v, r.omega, r.omega_c, r.tau_r, r.tau_l,
             has(static_cast<Status>(unsigned(r.status)), Status::torque_saturated)});
  }
  return acc.result();
}

/// The closed loop: trajectory, controller and plant stepped period by period, each period logged
/// (docs/theory.md section 5).
template <class Scalar>
class Simulation {
 public:
  /// Holds references: the trajectory, plant and controller must outlive it.
  /// Allocates the log (not real-time).
  Simulation(const Trajectory<Scalar>& trajectory, const Plant<Scalar>& plant, Controller<Scalar>& controller,
             const SimulationParams<Scalar>& params)
      : traj_(trajectory),
        plant_(plant),
        ctrl_(controller),
        p_((throw_if_invalid(params.validate()), params)),
        sensors_(p_.sensors, p_.control_period),
        sensing_(!p_.sensors.ideal()),
        // The motors' state, the torque noise's period or the wheels' travel are needed.
        detailed_plant_step_(sensing_ || plant.params().actuator.active() || plant.params().disturbance.noisy()) {
    static_assert(sizeof(LogRow<Scalar>) == kLogColumns * sizeof(Scalar), "LogRow must be densely packed");
    log_.reserve(std::size_t(p_.periods()));
    reset();
  }

  /// Back to t = 0 with the initial state; clears the log (keeps its memory).
  void reset() noexcept {
    k_ = 0;
    state_ = p_.initial_state;
    log_.clear();
    sensors_.reset(state_);
    wheel_change_.setZero();
    actuator_ = ActuatorState<Scalar>{};
    const PlantState<Scalar> first = sensing_ ? sensors_.measure(0, state_, wheel_change_) : state_;
    sensors_.reset(state_);  // measure() above only to start the controller from what it would see
    ctrl_.reset(all_finite(first) ? first : state_);
    faults_ = 0;
  }

  /// True when every period of the duration has run.
  bool done() const noexcept { return k_ >= p_.periods(); }

  /// One control period. Real-time safe (the log is preallocated). A
  /// faulted controller's zero torque is applied and counted.
  Status step() noexcept {
    if (done()) return Status::ok;
    const Scalar T = p_.control_period;
    const Scalar t = Scalar(double(k_) * double(T));  // no accumulated round-off in t
    const ReferenceSample<Scalar> ref = traj_.sample(t);
    const PlantState<Scalar> measured = sensing_ ? sensors_.measure(k_, state_, wheel_change_) : state_;
    ControlOutput<Scalar> out;
    Status s = ctrl_.step(ref, measured, T, out);
    if (is_fault(s)) {
      out.torque.setZero();
      ++faults_;
    }
    LogRow<Scalar> row;
    row.t = t;
    row.x = state_[0], row.y = state_[1], row.theta = state_[2];
    row.x_r = ref.pose[0], row.y_r = ref.pose[1], row.theta_r = ref.pose[2];
    row.v_r = ref.v, row.omega_r = ref.omega;
    row.e_x = out.error[0], row.e_y = out.error[1], row.e_theta = out.error[2];
    row.v = state_[3], row.omega = state_[4];
    row.v_c = out.command[0], row.omega_c = out.command[1];
    row.tau_r = out.torque[0], row.tau_l = out.torque[1];
    row.k_x = out.gains[0], row.k_y = out.gains[1], row.k_theta = out.gains[2];
    row.e_v = out.velocity_error[0], row.e_omega = out.velocity_error[1];
    row.status = Scalar(static_cast<unsigned>(s));
    row.x_m = measured[0], row.y_m = measured[1], row.theta_m = measured[2];
    row.v_m = measured[3], row.omega_m = measured[4];
    Status sp;
    if (detailed_plant_step_) {
      PlantStepInfo<Scalar> info;
      sp = plant_.step(state_, actuator_, out.torque, t, T, p_.substeps, &info);
      wheel_change_ = info.wheel_angle_change;
      row.tau_r_applied = info.applied_torque[0], row.tau_l_applied = info.applied_torque[1];
    } else {
      sp = plant_.step(state_, out.torque, t, T, p_.substeps);
      row.tau_r_applied = out.torque[0], row.tau_l_applied = out.torque[1];
    }
    log_.push_back(row);  // within the reserved capacity: no allocation
    ++k_;
    return s | sp;
  }

  /// Run to the end. Returns the number of faulted periods.
  long run() noexcept {
    while (!done()) step();
    return faults_;
  }

  /// The metrics of what has run so far, from the true tracking error
  /// (the reference against the true pose; with ideal sensors the same as
  /// the controller's error, bit for bit).
  Metrics metrics(double reach_threshold = 0.05) const noexcept {
    return log_metrics(log_, double(p_.control_period), p_.periods(), reach_threshold);
  }

  /// e_p of the reference against the true pose of a log row.
  static Vec3<Scalar> true_error(const LogRow<Scalar>& r) noexcept {
    return true_tracking_error(r);
  }

  /// The log so far, one row per period.
  const std::vector<LogRow<Scalar>>& log() const noexcept { return log_; }
  /// The plant's true state now.
  const PlantState<Scalar>& state() const noexcept { return state_; }
  /// The parameters it was built with.
  const SimulationParams<Scalar>& params() const noexcept { return p_; }
  /// Periods whose controller step faulted so far.
  long faults() const noexcept { return faults_; }

 private:
  const Trajectory<Scalar>& traj_;
  const Plant<Scalar>& plant_;
  Controller<Scalar>& ctrl_;
  SimulationParams<Scalar> p_;
  SensorModel<Scalar> sensors_;
  bool sensing_, detailed_plant_step_;
  std::vector<LogRow<Scalar>> log_;
  PlantState<Scalar> state_;
  ActuatorState<Scalar> actuator_;
  Vec2<Scalar> wheel_change_ = Vec2<Scalar>::Zero();  ///< the true wheel angle change over the last period
  long k_ = 0, faults_ = 0;
};

}  // namespace backstep
