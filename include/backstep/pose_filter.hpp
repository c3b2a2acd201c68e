// Floor 4: a complementary filter on the measured pose, for any controller
// (the `controller.pose_filter` section).
//
// A noisy pose makes every command noisy: the rate limiter then chatters
// and the adaptive tuners learn from noise (with 5 mm / 0.01 rad of pose
// noise the circle's K_y settles 20 % low). The velocity the robot
// measures (its wheel encoders) is far less noisy than its position fix,
// so the filter dead-reckons the pose with the measured velocity over each
// period (integrate_arc) and pulls it towards the measured pose with gain
//
//   α = dt / (τ + dt)   per period (a first-order low-pass of the pose fix
//                        with time constant τ, without its lag: the motion is
//                        predicted, only the fix's noise is averaged),
//
// the heading by its wrapped difference. A lost measurement (NaN) is passed
// on (the controller's fault path runs) while the filter dead-reckons on.
// Real-time safe: `step` is noexcept and allocation-free.
#pragma once

#include <memory>

#include "backstep/controller.hpp"

namespace backstep {

/// The pose filter's time constant (the `controller.pose_filter` section).
template <class Scalar>
struct PoseFilterParams {
  Scalar time_constant = Scalar(0);  ///< τ [s]; 0 = off

  /// An error unless the time constant is finite and >= 0.
  ParamError validate() const noexcept { return check_nonnegative("controller.pose_filter.time_constant", time_constant); }
};

/// Any Controller fed the complementary-filtered pose of the file comment
/// (docs/theory.md 11.4); forwards reset() and name().
template <class Scalar>
class PoseFilteredController final : public ControllerWrapper<Scalar> {
 public:
  /// Throws InvalidParameter for a negative time constant; takes ownership.
  PoseFilteredController(std::unique_ptr<Controller<Scalar>> inner, const PoseFilterParams<Scalar>& p)
      : ControllerWrapper<Scalar>((throw_if_invalid(p.validate()), std::move(inner))), p_(p) {}

  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    if (!valid_dt(dt)) return inner_->step(ref, measured, dt, out);
    // Dead reckoning over the period that ended, with the velocity measured at its start.
    const Vec3<Scalar> predicted = have_estimate_ ? integrate_arc(estimate_, velocity_, dt) : Vec3<Scalar>(measured.template head<3>());
    if (!all_finite(measured)) {
      if (have_estimate_ && all_finite(predicted)) estimate_ = predicted;
      return inner_->step(ref, measured, dt, out);
    }
    const Scalar alpha = dt / (p_.time_constant + dt);
    Vec3<Scalar> q = predicted;
    q[0] += alpha * (measured[0] - predicted[0]);
    q[1] += alpha * (measured[1] - predicted[1]);
    q[2] = wrap_angle(predicted[2] + alpha * wrap_angle(measured[2] - predicted[2]));
    if (all_finite(q)) {
      estimate_ = q;
      velocity_ = measured.template tail<2>();
      have_estimate_ = true;
    }
    PlantState<Scalar> filtered = measured;
    filtered.template head<3>() = estimate_;
    return inner_->step(ref, filtered, dt, out);
  }

  void reset(const PlantState<Scalar>& measured) noexcept override {
    have_estimate_ = all_finite(measured);
    if (have_estimate_) {
      estimate_ = measured.template head<3>();
      velocity_ = measured.template tail<2>();
    }
    inner_->reset(measured);
  }

  /// The filtered pose [x, y, θ].
  const Vec3<Scalar>& estimate() const noexcept { return estimate_; }

 private:
  using ControllerWrapper<Scalar>::inner_;
  PoseFilterParams<Scalar> p_;
  Vec3<Scalar> estimate_ = Vec3<Scalar>::Zero();
  Vec2<Scalar> velocity_ = Vec2<Scalar>::Zero();
  bool have_estimate_ = false;
};

}  // namespace backstep
