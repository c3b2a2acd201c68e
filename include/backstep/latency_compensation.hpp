// Floor 4: latency compensation for any controller (the
// `controller.latency_compensation` section).
//
// A measurement that arrives `delay` seconds late describes where the robot
// was, not where it is. The robot has since moved under the commands this
// controller issued over the last `delay` seconds, which it remembers. The
// compensator predicts the pose forward over them, each command's exact arc
// over its own period (integrate_arc, the odometry of kinematics.hpp), and
// hands the wrapped controller the predicted pose with the measured
// velocity: a Smith-predictor-like correction that assumes the robot
// followed its commands.
//
// Real-time safe: the history is a fixed-size ring (Capacity periods, a
// template parameter); `step` is noexcept and allocation-free.
#pragma once

#include <array>
#include <memory>

#include "backstep/controller.hpp"

namespace backstep {

/// The last commands and the periods they were held for, newest last.
template <class Scalar, int Capacity>
class CommandHistory {
 public:
  static_assert(Capacity > 0, "CommandHistory needs room for one command");

  void clear() noexcept { size_ = 0, next_ = 0; }
  void push(const Vec2<Scalar>& command, Scalar dt) noexcept {
    entries_[std::size_t(next_)] = {command, dt};
    next_ = (next_ + 1) % Capacity;
    if (size_ < Capacity) ++size_;
  }
  int size() const noexcept { return size_; }

  /// `pose` moved forward over the commands of the last `horizon` seconds
  /// (older ones first; the oldest partly, when the horizon ends inside its
  /// period). With too short a history, over all of it. Real-time safe.
  Vec3<Scalar> predict(const Vec3<Scalar>& pose, Scalar horizon) const noexcept {
    // Walk back from the newest to find where the horizon starts.
    int count = 0;
    Scalar covered = Scalar(0), first_part = Scalar(0);
    while (count < size_ && covered < horizon) {
      const Entry& e = at_back(count);
      first_part = std::min(e.dt, horizon - covered);
      covered += e.dt;
      ++count;
    }
    Vec3<Scalar> q = pose;
    for (int i = count - 1; i >= 0; --i) {
      const Entry& e = at_back(i);
      q = integrate_arc(q, e.command, i == count - 1 ? first_part : e.dt);
    }
    return q;
  }

 private:
  struct Entry {
    Vec2<Scalar> command = Vec2<Scalar>::Zero();
    Scalar dt = Scalar(0);
  };
  // i = 0: the newest.
  const Entry& at_back(int i) const noexcept { return entries_[std::size_t((next_ - 1 - i + 2 * Capacity) % Capacity)]; }

  std::array<Entry, std::size_t(Capacity)> entries_{};
  int size_ = 0, next_ = 0;
};

/// The delay to compensate (controller.latency_compensation.delay).
template <class Scalar>
struct LatencyCompensation {
  Scalar delay = Scalar(0);  ///< [s]; 0 = off

  ParamError validate() const noexcept { return check_nonnegative("controller.latency_compensation.delay", delay); }
};

/// Any Controller with its measured pose predicted forward over `delay`
/// from its own command history. Forwards reset() and name(); the wrapped
/// controller is reachable for inspection. A faulted step records the last
/// command again (the robot coasts on), so the prediction stays in step.
template <class Scalar, int Capacity = 256>
class LatencyCompensatedController final : public Controller<Scalar> {
 public:
  /// Throws InvalidParameter for a negative delay; takes ownership.
  LatencyCompensatedController(std::unique_ptr<Controller<Scalar>> inner, const LatencyCompensation<Scalar>& p)
      : inner_((throw_if_invalid(p.validate()), std::move(inner))), p_(p) {}

  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    PlantState<Scalar> predicted = measured;
    if (all_finite(measured) && valid_dt(dt))
      predicted.template head<3>() = history_.predict(Vec3<Scalar>(measured.template head<3>()), p_.delay);
    const Status s = inner_->step(ref, predicted, dt, out);
    if (valid_dt(dt)) {
      if (!is_fault(s)) last_ = out.command;
      history_.push(last_, dt);
    }
    return s;
  }

  void reset(const PlantState<Scalar>& measured) noexcept override {
    history_.clear();
    last_ = measured.template tail<2>();
    inner_->reset(measured);
  }
  const char* name() const noexcept override { return inner_->name(); }

  const Controller<Scalar>& inner() const noexcept { return *inner_; }
  Controller<Scalar>& inner() noexcept { return *inner_; }
  const LatencyCompensation<Scalar>& params() const noexcept { return p_; }

 private:
  std::unique_ptr<Controller<Scalar>> inner_;
  LatencyCompensation<Scalar> p_;
  CommandHistory<Scalar, Capacity> history_;
  Vec2<Scalar> last_ = Vec2<Scalar>::Zero();
};

}  // namespace backstep
