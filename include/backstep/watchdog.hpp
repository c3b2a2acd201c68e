// Floor 4: a watchdog that brakes. Wraps any controller; while measurements
// arrive it only passes them through. When none that the controller could
// use has arrived for `timeout` seconds (a missing measurement, NaN, or a
// step the controller faulted on), the robot is decelerated to rest at the
// acceleration limits [accel_max, alpha_max] from the last valid velocity,
// open loop through the nominal model's inverse dynamics
//     τ = B̄⁻¹ [ M̄ a + ω̂ N η̂ + F̄ η̂ ],   a = −sign(η̂) min(|η̂|/dt, a_max)
// (the estimate η̂ follows the braking profile), then zero torque is held:
// with the estimate at rest, zero wheel speed is what the robot does.
// With controller.limits.physical the brake keeps to the supports' limits
// too (traction_limits.hpp): the deceleration within the summed torque's
// range at ω̂, each wheel's torque within its traction, and the estimate
// follows the deceleration those torques give (status traction_limited
// when they bound it). Shorter gaps keep today's behaviour: the wrapped controller's fault,
// zero torque (the robot coasts). When a valid measurement returns, the
// wrapped controller restarts from it (reset: its rate limiter starts at
// the measured velocity; adapted gains and weights restart too) and tracks.
// Status: watchdog_braking while braking, watchdog_holding once at rest;
// neither is a fault (the torque is a computed one). Real-time safe.
#pragma once

#include <memory>

#include "backstep/controller.hpp"
#include "backstep/dynamics.hpp"
#include "backstep/traction_limits.hpp"
#include "backstep/wheel_pd.hpp"

namespace backstep {

/// What the watchdog needs (config: controller.watchdog.timeout; the rest
/// from the scenario's limits, robot and wheel loop).
template <class Scalar>
struct WatchdogParams {
  Scalar timeout = std::numeric_limits<Scalar>::infinity();  ///< [s] without a valid measurement; .inf = off
  Vec2<Scalar> deceleration = Vec2<Scalar>(Scalar(5), Scalar(30));  ///< [m/s², rad/s²]: the acceleration limits
  RobotParams<Scalar> model;       ///< the nominal robot the braking torque is computed for
  Scalar torque_max = Scalar(10);  ///< per-wheel |τ| [N m]
  PhysicalLimits<Scalar> physical;  ///< controller.limits.physical: brake within the supports' limits

  /// Whether a timeout is set.
  bool enabled() const noexcept { return timeout < std::numeric_limits<Scalar>::infinity(); }

  /// The first invalid parameter, naming its key.
  ParamError validate() const noexcept {
    if (!(timeout > Scalar(0))) return {"controller.watchdog.timeout", double(timeout), "> 0 [s] (or .inf: off)"};
    ParamError e;
    if (!(e = check_positive("controller.limits.accel_max", deceleration[0])).ok()) return e;
    if (!(e = check_positive("controller.limits.alpha_max", deceleration[1])).ok()) return e;
    if (!(e = model.validate()).ok()) return e;
    if (!(e = physical.validate()).ok()) return e;
    return check_positive("controller.wheel_pd.torque_max", torque_max);
  }
};

/// Any controller, with the brake of the file comment around it.
template <class Scalar>
class WatchdogController final : public ControllerWrapper<Scalar> {
  using ControllerWrapper<Scalar>::inner_;

 public:
  /// What the watchdog does: pass through, brake open loop, or hold at rest.
  enum class Mode : std::uint8_t { tracking, braking, holding };

  /// Validates (throws InvalidParameter) and evaluates the nominal M̄, N, F̄, B̄⁻¹ once.
  WatchdogController(std::unique_ptr<Controller<Scalar>> inner, const WatchdogParams<Scalar>& p)
      : ControllerWrapper<Scalar>(std::move(inner)), p_((throw_if_invalid(p.validate()), p)), limiter_(p.physical) {
    const ReducedDynamics<Scalar> model(p.model, WheelFriction<Scalar>{});
    M_ = model.mass_matrix();
    N_ = model.coriolis_factor();
    F_ = model.friction_matrix();
    B_ = model.input_matrix();
    B_inv_ = B_.inverse();
    M_inv_ = M_.inverse();
  }

  /// One period. Real-time safe.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    if (!valid_dt(dt)) return inner_->step(ref, measured, dt, out);
    if (all_finite(measured)) {
      if (mode_ != Mode::tracking) {
        inner_->reset(measured);
        mode_ = Mode::tracking;
      }
      const Status s = inner_->step(ref, measured, dt, out);
      if (!is_fault(s)) {
        since_valid_ = Scalar(0);
        estimate_ = measured.template tail<2>();
        return s;
      }
      return missing(dt, out, s);
    }
    return missing(dt, out, inner_->step(ref, measured, dt, out));
  }

  /// The wrapped controller's reset, and tracking again.
  void reset(const PlantState<Scalar>& measured) noexcept override {
    inner_->reset(measured);
    mode_ = Mode::tracking;
    since_valid_ = Scalar(0);
    estimate_ = all_finite(measured) ? Vec2<Scalar>(measured.template tail<2>()) : Vec2<Scalar>::Zero();
  }
  /// The current mode.
  Mode mode() const noexcept { return mode_; }
  /// The velocity estimate [v̂, ω̂] the brake works from.
  const Vec2<Scalar>& estimate() const noexcept { return estimate_; }
  /// The parameters it was built with.
  const WatchdogParams<Scalar>& params() const noexcept { return p_; }

 private:
  // A period without a usable measurement; `faulted` is the wrapped controller's status.
  Status missing(Scalar dt, ControlOutput<Scalar>& out, Status faulted) noexcept {
    since_valid_ += dt;
    if (mode_ == Mode::tracking && !(since_valid_ + dt * Scalar(1e-6) >= p_.timeout)) return faulted;
    if (mode_ == Mode::tracking) mode_ = Mode::braking;
    out.velocity_error.setZero();
    if (mode_ == Mode::holding) {
      out.torque.setZero();
      out.command.setZero();
      return Status::watchdog_holding;
    }
    const Vec2<Scalar> eta = estimate_;
    // The deceleration the limits allow: accel_max, alpha_max, and with the physical limits the v̇ the
    // supports carry at ω̂ (braking forward unloads the caster side: the range's lower end).
    Vec2<Scalar> decel = p_.deceleration;
    if (limiter_.enabled()) {
      const Vec2<Scalar> range = limiter_.acceleration_range(eta[1]);
      decel[0] = std::min(decel[0], std::max(Scalar(0), eta[0] > Scalar(0) ? -range[0] : range[1]));
    }
    Vec2<Scalar> a, next;
    for (int i = 0; i < 2; ++i) {
      const Scalar change = std::min(std::abs(eta[i]), decel[i] * dt);
      a[i] = eta[i] > Scalar(0) ? -change / dt : change / dt;
      next[i] = eta[i] > Scalar(0) ? eta[i] - change : eta[i] + change;
    }
    const Vec2<Scalar> drag = (eta[1] * N_ + F_) * eta;
    const Vec2<Scalar> tau = B_inv_ * (M_ * a + drag);
    bool saturated = false;
    Status status = Status::watchdog_braking;
    Vec2<Scalar> torque = all_finite(tau) ? saturate_torque(tau, p_.torque_max, true, &saturated) : Vec2<Scalar>::Zero();
    torque = limiter_.clip(torque, status);
    if (has(status, Status::traction_limited)) {
      // Torques the supports bound brake less: the estimate follows what they give, never past rest.
      const Vec2<Scalar> given = M_inv_ * (B_ * torque - drag);
      for (int i = 0; i < 2; ++i) {
        const Scalar n = eta[i] + given[i] * dt;
        next[i] = eta[i] > Scalar(0) ? std::min(std::max(n, Scalar(0)), eta[i]) : std::max(std::min(n, Scalar(0)), eta[i]);
      }
    }
    estimate_ = next;
    out.torque = torque;
    out.command = estimate_;
    if (estimate_[0] == Scalar(0) && estimate_[1] == Scalar(0)) mode_ = Mode::holding;
    return saturated ? status | Status::torque_saturated : status;
  }

  WatchdogParams<Scalar> p_;
  PhysicalLimiter<Scalar> limiter_;
  Mat2<Scalar> M_, N_, F_, B_, B_inv_, M_inv_;
  Mode mode_ = Mode::tracking;
  Scalar since_valid_ = Scalar(0);
  Vec2<Scalar> estimate_ = Vec2<Scalar>::Zero();
};

}  // namespace backstep
