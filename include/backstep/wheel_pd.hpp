// Floor 3: the PD wheel-velocity loop (paper eqs. 16–17, docs/theory.md
// 5.3), in wheel space.
//
//   e_c = φ̇_c − φ̇           (commanded minus measured wheel speeds, rad/s)
//   τ   = K_P e_c + K_D ė_c,  ė_c low-pass filtered with time constant T_f
//
// then each torque saturated at the actuator limit. With curvature keeping
// both torques are scaled by the same factor instead, so their ratio (and so
// the ratio of push to turn) survives saturation.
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

  /// The first parameter out of range (kp > 0, kd and T_f >= 0, torque_max > 0), or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.wheel_pd.kp[0]", kp[0])).ok()) return e;
    if (!(e = check_positive("controller.wheel_pd.kp[1]", kp[1])).ok()) return e;
    if (!(e = check_nonnegative("controller.wheel_pd.kd[0]", kd[0])).ok()) return e;
    if (!(e = check_nonnegative("controller.wheel_pd.kd[1]", kd[1])).ok()) return e;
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

  /// Forget the derivative history (the next step's ė_c is zero).
  void reset() noexcept {
    has_last_ = false;
    rate_.setZero();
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
    const Vec2<Scalar> raw = p_.kp.cwiseProduct(e) + p_.kd.cwiseProduct(rate);
    // Finite inputs can still overflow (float, |ω| near its maximum): a fault,
    // and the filter keeps its state rather than an Inf it could not leave.
    if (!all_finite(raw) || !all_finite(rate)) return Status::fault_invalid_input;
    rate_ = rate;
    last_error_ = e;
    has_last_ = true;
    out.error = e;
    out.error_rate = rate_;
    bool saturated = false;
    out.torque = saturate_torque(raw, p_.torque_max, p_.curvature_keeping, &saturated);
    return saturated ? Status::torque_saturated : Status::ok;
  }

  /// The parameters it was built with.
  const WheelPdParams<Scalar>& params() const noexcept { return p_; }

 private:
  WheelPdParams<Scalar> p_;
  Vec2<Scalar> last_error_ = Vec2<Scalar>::Zero();
  Vec2<Scalar> rate_ = Vec2<Scalar>::Zero();
  bool has_last_ = false;
};

}  // namespace backstep
