// Floor 4: latency compensation for any controller (the
// `controller.latency_compensation` section).
//
// A measurement that arrives `delay` seconds late describes where the robot
// was, not where it is. The robot has since moved under what this
// controller output over the last `delay` seconds, which it remembers. The
// compensator predicts the state forward over that history and hands the
// wrapped controller the prediction (a Smith predictor). Two predictors:
//  - `commands`: the pose along each command's exact arc over its own
//    period (integrate_arc, the odometry of kinematics.hpp), the velocity
//    as measured: the robot assumed to have followed its commands;
//  - `model` (default): the velocity through the nominal reduced dynamics
//    driven by the torques it output (RK4 over each period, the torque
//    held), the pose along the arcs of the predicted velocities; plus the
//    model's own error: what it predicted for the instant the new
//    measurement describes, against that measurement, low-pass filtered
//    (time constant `correction_time_constant`), so friction, a torque bias
//    or a wrong mass do not leave the prediction biased.
// The velocity matters: the PD wheel loop fed a velocity even one period
// late rings at its torque limit (measured on the circle: a 10 ms delay
// saturates the torque 65 % of the time); `commands` leaves that as it is.
//
// Real-time safe: the histories are fixed-size rings (Capacity periods, a
// template parameter); `step` is noexcept and allocation-free.
#pragma once

#include <array>
#include <cmath>
#include <memory>

#include "backstep/controller.hpp"
#include "backstep/dynamics.hpp"
#include "backstep/rk4.hpp"

namespace backstep {

/// How the state is predicted over the delay (see the file comment).
enum class LatencyPredictor : std::uint8_t { commands, model };

/// The delay to compensate (controller.latency_compensation).
template <class Scalar>
struct LatencyCompensation {
  Scalar delay = Scalar(0);  ///< [s]; 0 = off
  /// how the state is predicted over the delay
  LatencyPredictor predictor = LatencyPredictor::model;
  Scalar correction_time_constant = Scalar(0.1);  ///< [s] of the model-error filter (`model`); 0 = unfiltered
  RobotParams<Scalar> robot;  ///< the nominal robot the `model` predictor integrates (the builder fills it)

  /// The first parameter out of range, named by its key (the robot too when the
  /// model predicts), or no error.
  ParamError validate() const noexcept {
    ParamError e = check_nonnegative("controller.latency_compensation.delay", delay);
    if (!e.ok()) return e;
    if (!(e = check_nonnegative("controller.latency_compensation.correction_time_constant", correction_time_constant))
             .ok())
      return e;
    return predictor == LatencyPredictor::model ? robot.validate() : ParamError{};
  }
};

/// The last `Capacity` values pushed, newest at back(0). Real-time safe.
template <class T, int Capacity>
class RingBuffer {
 public:
  static_assert(Capacity > 0, "a RingBuffer needs room for one value");

  /// Forget every value.
  void clear() noexcept { size_ = 0, next_ = 0; }
  /// Add x as the newest (the oldest is dropped when full).
  void push(const T& x) noexcept {
    values_[std::size_t(next_)] = x;
    next_ = (next_ + 1) % Capacity;
    if (size_ < Capacity) ++size_;
  }
  /// Values held (at most Capacity).
  int size() const noexcept { return size_; }
  /// i = 0: the newest; i < size().
  const T& back(int i) const noexcept { return values_[std::size_t((next_ - 1 - i + 2 * Capacity) % Capacity)]; }

 private:
  std::array<T, std::size_t(Capacity)> values_{};
  int size_ = 0, next_ = 0;
};

/// What the controller output over the last periods.
template <class Scalar, int Capacity>
class CommandHistory {
 public:
  /// One period's output: the command, the torque and how long they were held.
  struct Entry {
    Vec2<Scalar> command = Vec2<Scalar>::Zero();  ///< [v_c, ω_c]
    Vec2<Scalar> torque = Vec2<Scalar>::Zero();   ///< [τ_R, τ_L] [N m]
    Scalar dt = Scalar(0);                        ///< how long it was held [s]
  };

  /// Forget every period.
  void clear() noexcept { ring_.clear(); }
  /// Record the output held over the period that starts now.
  void push(const Entry& e) noexcept { ring_.push(e); }
  /// Periods held (at most Capacity).
  int size() const noexcept { return ring_.size(); }

  /// Calls f(entry, duration) for the periods of the last `horizon` seconds,
  /// oldest first; the oldest only for the part inside the horizon. With too
  /// short a history, for all of it. Real-time safe.
  template <class F>
  void for_each_within(Scalar horizon, F&& f) const noexcept {
    int count = 0;
    Scalar covered = Scalar(0), first_part = Scalar(0);
    while (count < ring_.size() && covered < horizon) {
      const Entry& e = ring_.back(count);
      first_part = std::min(e.dt, horizon - covered);
      covered += e.dt;
      ++count;
    }
    for (int i = count - 1; i >= 0; --i) f(ring_.back(i), i == count - 1 ? first_part : ring_.back(i).dt);
  }

  /// `pose` moved along the commands' arcs over the last `horizon` seconds.
  Vec3<Scalar> predict(const Vec3<Scalar>& pose, Scalar horizon) const noexcept {
    Vec3<Scalar> q = pose;
    for_each_within(horizon, [&](const Entry& e, Scalar dt) noexcept { q = integrate_arc(q, e.command, dt); });
    return q;
  }

 private:
  RingBuffer<Entry, Capacity> ring_;
};

/// Any Controller with its measurement predicted forward over `delay` from
/// its own output history. Forwards reset() and name(); the wrapped
/// controller is reachable for inspection. A faulted step (zero torque)
/// records the last command and a zero torque: the robot coasts on.
template <class Scalar, int Capacity = 256>
class LatencyCompensatedController final : public ControllerWrapper<Scalar> {
 public:
  /// The history of commands and torques it predicts from.
  using History = CommandHistory<Scalar, Capacity>;

  /// Throws InvalidParameter for a negative delay or an invalid robot; takes ownership.
  LatencyCompensatedController(std::unique_ptr<Controller<Scalar>> inner, const LatencyCompensation<Scalar>& p)
      : ControllerWrapper<Scalar>((throw_if_invalid(p.validate()), std::move(inner))), p_(p), model_(p.robot) {}

  /// The inner controller's step on the measured pose predicted over the delay; records the command.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    PlantState<Scalar> predicted = measured;
    Vec2<Scalar> model_velocity = measured.template tail<2>();
    if (all_finite(measured) && valid_dt(dt)) {
      predicted = predict(measured);
      model_velocity = predicted.template tail<2>();
      if (p_.predictor == LatencyPredictor::model) {
        update_correction(measured, dt);
        predicted.template tail<2>() += correction_;
      }
    }
    const Status s = inner_->step(ref, predicted, dt, out);
    if (valid_dt(dt)) {
      if (!is_fault(s)) last_command_ = out.command;
      history_.push({last_command_, is_fault(s) ? Vec2<Scalar>::Zero() : Vec2<Scalar>(out.torque), dt});
      model_velocities_.push(model_velocity);
    }
    return s;
  }

  /// The measured state moved forward over the delay by the predictor,
  /// without the model-error correction. Real-time safe.
  PlantState<Scalar> predict(const PlantState<Scalar>& measured) const noexcept {
    PlantState<Scalar> x = measured;
    if (p_.predictor == LatencyPredictor::commands) {
      x.template head<3>() = history_.predict(Vec3<Scalar>(measured.template head<3>()), p_.delay);
      return x;
    }
    Vec3<Scalar> q = measured.template head<3>();
    Vec2<Scalar> eta = measured.template tail<2>();
    history_.for_each_within(p_.delay, [&](const typename History::Entry& e, Scalar dt) noexcept {
      const Vec2<Scalar> u = model_.input_acceleration(e.torque);
      const auto f = [&](Scalar, const Vec2<Scalar>& n) noexcept { return model_.acceleration_from_input(n, u); };
      const Vec2<Scalar> next = rk4_step(f, Scalar(0), eta, dt);
      q = integrate_arc(q, Vec2<Scalar>((eta + next) / Scalar(2)), dt);
      eta = next;
    });
    if (!all_finite(q) || !all_finite(eta)) return measured;  // a prediction that overflows: the measurement
    x << q[0], q[1], q[2], eta[0], eta[1];
    return x;
  }

  void reset(const PlantState<Scalar>& measured) noexcept override {
    history_.clear();
    model_velocities_.clear();
    correction_.setZero();
    last_command_ = measured.template tail<2>();
    inner_->reset(measured);
  }

  /// The delay it compensates.
  const LatencyCompensation<Scalar>& params() const noexcept { return p_; }
  /// The filtered model error added to the predicted velocity [m/s, rad/s].
  const Vec2<Scalar>& velocity_correction() const noexcept { return correction_; }

 private:
  // The model predicted, `delay` ago, the velocity of the instant this
  // measurement describes: their difference is its error.
  void update_correction(const PlantState<Scalar>& measured, Scalar dt) noexcept {
    const int lag = int(std::lround(double(p_.delay) / double(dt)));
    if (lag < 1 || model_velocities_.size() < lag) return;
    const Vec2<Scalar> error = Vec2<Scalar>(measured.template tail<2>()) - model_velocities_.back(lag - 1);
    if (!all_finite(error)) return;  // that prediction came from a lost measurement
    const Scalar gain = dt / (p_.correction_time_constant + dt);
    correction_ += gain * (error - correction_);
  }

  using ControllerWrapper<Scalar>::inner_;
  LatencyCompensation<Scalar> p_;
  ReducedDynamics<Scalar> model_;
  History history_;
  RingBuffer<Vec2<Scalar>, Capacity> model_velocities_;  ///< the uncorrected predictions, newest last
  Vec2<Scalar> correction_ = Vec2<Scalar>::Zero();
  Vec2<Scalar> last_command_ = Vec2<Scalar>::Zero();
};

}  // namespace backstep
