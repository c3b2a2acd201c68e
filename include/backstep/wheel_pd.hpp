// Floor 3: the PD wheel-velocity loop (paper eqs. 16–17, docs/theory.md
// 5.3), in wheel space, with optional integral action (a PI-D loop).
//
//   e_c = φ̇_c − φ̇           (commanded minus measured wheel speeds, rad/s)
//   τ   = K_P e_c + K_D ė_c + K_I ∫e_c dt,  ė_c low-pass filtered (T_f)
//
// then each torque saturated at the actuator limit. With curvature keeping
// both torques are scaled by the same factor instead, so their ratio (and so
// the ratio of push to turn) survives saturation.
//
// The integral (K_I > 0; 0, the default, is the paper's PD loop, computed
// as before) rejects what a proportional loop leaves as a steady error:
// friction, a load torque, a slope. Anti-windup by conditional integration:
// a period's e_c dt is kept only where the torque it gave reached the wheel
// unclipped, or where it unwinds a clipped one (e_c against τ's sign).
// Clipped means by this loop's saturation (with curvature keeping both
// wheels are then clipped) or downstream: a caller that bounds the torque
// further (the traction limits) reports what it applied with limited(), so
// the integral never winds up while a wheel is at a limit.
#pragma once

#include "backstep/types.hpp"

namespace backstep {

/// Gains and limits of the PD wheel-velocity loop (docs/theory.md 5.3, 5.4).
template <class Scalar>
struct WheelPdParams {
  Vec2<Scalar> kp = Vec2<Scalar>::Constant(Scalar(5));     ///< K_PR, K_PL [N m s/rad]
  Vec2<Scalar> kd = Vec2<Scalar>::Constant(Scalar(0.02));  ///< K_DR, K_DL [N m s²/rad]
  Scalar derivative_filter = Scalar(0.02);  ///< T_f [s], first-order filter on ė_c (0 = unfiltered)
  Scalar torque_max = Scalar(10);           ///< per-wheel |τ| limit [N m]
  bool curvature_keeping = true;            ///< scale both torques together when one saturates
  Vec2<Scalar> ki = Vec2<Scalar>::Zero();   ///< K_IR, K_IL [N m/rad]; 0 = the PD loop (last: aggregates keep their order)

  /// Whether the loop has integral action.
  bool integrating() const noexcept { return (ki.array() != Scalar(0)).any(); }

  /// The first parameter out of range (kp > 0, kd, ki and T_f >= 0, torque_max > 0), or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.wheel_pd.kp[0]", kp[0])).ok()) return e;
    if (!(e = check_positive("controller.wheel_pd.kp[1]", kp[1])).ok()) return e;
    if (!(e = check_nonnegative("controller.wheel_pd.kd[0]", kd[0])).ok()) return e;
    if (!(e = check_nonnegative("controller.wheel_pd.kd[1]", kd[1])).ok()) return e;
    if (!(e = check_nonnegative("controller.wheel_pd.ki[0]", ki[0])).ok()) return e;
    if (!(e = check_nonnegative("controller.wheel_pd.ki[1]", ki[1])).ok()) return e;
    if (!(e = check_nonnegative("controller.wheel_pd.derivative_filter", derivative_filter)).ok()) return e;
    return check_positive("controller.wheel_pd.torque_max", torque_max);
  }
};

/// What one step of the wheel loop computed.
template <class Scalar>
struct WheelPdOutput {
  Vec2<Scalar> torque = Vec2<Scalar>::Zero();      ///< [τ_R, τ_L] after saturation [N m]
  Vec2<Scalar> error = Vec2<Scalar>::Zero();       ///< e_c [rad/s]
  Vec2<Scalar> error_rate = Vec2<Scalar>::Zero();  ///< filtered ė_c [rad/s²]
  Vec2<Scalar> integral = Vec2<Scalar>::Zero();    ///< ∫e_c dt kept after this step [rad] (0 without K_I)
};

/// Saturate a torque pair at ±limit; with `keep_ratio` scale both together.
template <class Scalar>
Vec2<Scalar> saturate_torque(const Vec2<Scalar>& tau, Scalar limit, bool keep_ratio, bool* saturated) noexcept {
  const Scalar peak = tau.cwiseAbs().maxCoeff();
  *saturated = peak > limit;
  if (!*saturated) return tau;
  // peak · (limit / peak) can round to one ulp above the limit: clamp too.
  if (keep_ratio) return (tau * (limit / peak)).cwiseMax(-limit).cwiseMin(limit);
  return tau.cwiseMax(-limit).cwiseMin(limit);
}

/// The PD loop from wheel-speed command to wheel torque, with a filtered
/// derivative and a saturation that can keep the curvature.
template <class Scalar>
class WheelPd {
 public:
  /// Validates params (throws InvalidParameter naming the key).
  explicit WheelPd(const WheelPdParams<Scalar>& params = {}) : p_(params) { throw_if_invalid(params.validate()); }

  /// Forget the derivative history (the next step's ė_c is zero) and the integral.
  void reset() noexcept {
    has_last_ = false;
    rate_.setZero();
    integral_.setZero();
    before_.setZero();
  }

  /// One period. Real-time safe. On a fault the torque is zero and the
  /// filter state is unchanged.
  Status step(const Vec2<Scalar>& wheel_speed_command, const Vec2<Scalar>& wheel_speed, Scalar dt,
              WheelPdOutput<Scalar>& out) noexcept {
    out.torque.setZero();
    if (!valid_dt(dt)) return Status::fault_invalid_dt;
    if (!all_finite(wheel_speed_command) || !all_finite(wheel_speed)) return Status::fault_invalid_input;
    const Vec2<Scalar> e = wheel_speed_command - wheel_speed;
    // Backward-Euler discretisation of T_f ḋ + d = ė: stable for any dt.
    const Vec2<Scalar> rate =
        has_last_ ? Vec2<Scalar>((p_.derivative_filter * rate_ + (e - last_error_)) / (p_.derivative_filter + dt))
                  : rate_;
    Vec2<Scalar> raw = p_.kp.cwiseProduct(e) + p_.kd.cwiseProduct(rate);
    const bool integrating = p_.integrating();
    const Vec2<Scalar> integral = integrating ? Vec2<Scalar>(integral_ + e * dt) : integral_;
    if (integrating) raw += p_.ki.cwiseProduct(integral);
    // Finite inputs can still overflow (float, |ω| near its maximum): a fault,
    // and the filter keeps its state rather than an Inf it could not leave.
    if (!all_finite(raw) || !all_finite(rate) || !all_finite(integral)) return Status::fault_invalid_input;
    rate_ = rate;
    last_error_ = e;
    has_last_ = true;
    out.error = e;
    out.error_rate = rate_;
    bool saturated = false;
    out.torque = saturate_torque(raw, p_.torque_max, p_.curvature_keeping, &saturated);
    if (integrating) {
      before_ = integral_;
      integral_ = integral;
      if (saturated) keep_unwinding(raw, out.torque, e);
      out.integral = integral_;
    }
    return saturated ? Status::torque_saturated : Status::ok;
  }

  /// What a caller applied after bounding this step's torque further (the
  /// traction limits): where it is not the torque the step gave, that step's
  /// integration is undone unless it unwinds the torque. Real-time safe; no
  /// effect without K_I or when `applied` is the step's own torque.
  void limited(const Vec2<Scalar>& given, const Vec2<Scalar>& applied) noexcept {
    if (!p_.integrating() || given == applied) return;
    keep_unwinding(given, applied, last_error_);
  }

  /// The parameters it was built with.
  const WheelPdParams<Scalar>& params() const noexcept { return p_; }

 private:
  // Conditional integration: the period's e dt stays only where the wheel was not clipped (wanted ==
  // applied) or where e turns the torque back from the limit (e against the wanted torque's sign).
  void keep_unwinding(const Vec2<Scalar>& wanted, const Vec2<Scalar>& applied, const Vec2<Scalar>& e) noexcept {
    for (int i = 0; i < 2; ++i) {
      const bool clipped = applied[i] != wanted[i];
      if (clipped && e[i] * wanted[i] > Scalar(0)) integral_[i] = before_[i];
    }
  }

  WheelPdParams<Scalar> p_;
  Vec2<Scalar> integral_ = Vec2<Scalar>::Zero();  // ∫e_c dt kept
  Vec2<Scalar> before_ = Vec2<Scalar>::Zero();    // the integral before the last step
  Vec2<Scalar> last_error_ = Vec2<Scalar>::Zero();
  Vec2<Scalar> rate_ = Vec2<Scalar>::Zero();
  bool has_last_ = false;
};

}  // namespace backstep
