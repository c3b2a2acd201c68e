// Floor 2: Kanayama's back-stepping kinematic controller (Kanayama et al.,
// ICRA 1990; paper eqs. 11–15), with the speed and acceleration limits any
// real base has.
//
//   e_p = T_e(θ)(q_r − q), e_θ wrapped
//   v_c = v_r cos e_θ + K_x e_x
//   ω_c = ω_r + v_r (K_y e_y + K_θ sin e_θ)
#pragma once

#include "backstep/kinematics.hpp"
#include "backstep/trajectory.hpp"

namespace backstep {

/// Kanayama's gains α = [K_x, K_y, K_θ].
template <class Scalar>
struct KanayamaGains {
  Scalar k_x = Scalar(1);       ///< [1/s]
  Scalar k_y = Scalar(55);      ///< [1/m²]
  Scalar k_theta = Scalar(15);  ///< [1/m]

  /// The gains as [K_x, K_y, K_θ].
  Vec3<Scalar> vector() const noexcept { return Vec3<Scalar>(k_x, k_y, k_theta); }
  /// The gains from [K_x, K_y, K_θ].
  static KanayamaGains from_vector(const Vec3<Scalar>& k) noexcept { return {k[0], k[1], k[2]}; }

  /// Lyapunov stability needs every gain positive.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.gains.k_x", k_x)).ok()) return e;
    if (!(e = check_positive("controller.gains.k_y", k_y)).ok()) return e;
    return check_positive("controller.gains.k_theta", k_theta);
  }
};

/// Limits on the commanded body velocity. +inf disables a limit.
template <class Scalar>
struct VelocityLimits {
  Scalar v_max = Scalar(1.5);        ///< |v_c| [m/s]
  Scalar omega_max = Scalar(4);      ///< |ω_c| [rad/s]
  Scalar accel_max = Scalar(5);      ///< |v̇_c| [m/s²]
  Scalar alpha_max = Scalar(30);     ///< |ω̇_c| [rad/s²]

  /// The first limit that is not finite and > 0, or no error.
  ParamError validate() const noexcept {
    const auto pos_or_inf = [](const char* key, Scalar v) -> ParamError {
      return (v > Scalar(0) && !std::isnan(v)) ? ParamError{} : ParamError{key, double(v), "> 0 (or .inf for no limit)"};
    };
    ParamError e;
    if (!(e = pos_or_inf("controller.limits.v_max", v_max)).ok()) return e;
    if (!(e = pos_or_inf("controller.limits.omega_max", omega_max)).ok()) return e;
    if (!(e = pos_or_inf("controller.limits.accel_max", accel_max)).ok()) return e;
    return pos_or_inf("controller.limits.alpha_max", alpha_max);
  }
};

/// Kanayama's Lyapunov function V = ½(e_x² + e_y²) + (1 − cos e_θ)/K_y.
template <class Scalar>
Scalar kanayama_lyapunov(const Vec3<Scalar>& e, Scalar k_y) noexcept {
  return Scalar(0.5) * (e[0] * e[0] + e[1] * e[1]) + (Scalar(1) - std::cos(e[2])) / k_y;
}

/// Kanayama's law without limits: [v_c, ω_c] from e_p, the reference speeds and the gains.
template <class Scalar>
Vec2<Scalar> kanayama_law(const Vec3<Scalar>& e, Scalar v_r, Scalar omega_r, const KanayamaGains<Scalar>& k) noexcept {
  Scalar s, c;
  sin_cos(e[2], s, c);  // e_θ is small while tracking: no libm call then
  return Vec2<Scalar>(v_r * c + k.k_x * e[0], omega_r + v_r * (k.k_y * e[1] + k.k_theta * s));
}

/// What one step of the kinematic law computed.
template <class Scalar>
struct KanayamaOutput {
  Vec3<Scalar> error = Vec3<Scalar>::Zero();        ///< e_p = [e_x, e_y, e_θ]
  Vec2<Scalar> command = Vec2<Scalar>::Zero();      ///< [v_c, ω_c] after limits
  Vec2<Scalar> unlimited = Vec2<Scalar>::Zero();    ///< [v_c, ω_c] before limits
  Vec2<Scalar> command_rate = Vec2<Scalar>::Zero(); ///< [v̇_c, ω̇_c] over this period (feed-forward)
};

/// The kinematic controller with its one piece of state: the last command,
/// which the acceleration limit works from.
template <class Scalar>
class KanayamaController {
 public:
  /// Validates limits (throws InvalidParameter).
  explicit KanayamaController(const VelocityLimits<Scalar>& limits = {}) : limits_(limits) {
    throw_if_invalid(limits.validate());
  }

  /// Start the rate limiter from a known command (e.g. the measured velocity).
  void reset(const Vec2<Scalar>& last_command = Vec2<Scalar>::Zero()) noexcept { last_ = last_command; }

  /// Bound v̇_c further to [lo, hi] (within ±accel_max), from the next step
  /// on: the traction and tipping limits of the moment (traction_limits.hpp).
  /// Real-time safe.
  void set_acceleration_range(Scalar lo, Scalar hi) noexcept {
    accel_lo_ = lo;
    accel_hi_ = hi;
  }

  /// One control period. Real-time safe. On a fault `out` holds a zero
  /// command rate and the last valid command, and the state is unchanged.
  Status step(const ReferenceSample<Scalar>& ref, const Vec3<Scalar>& pose, const KanayamaGains<Scalar>& gains,
              Scalar dt, KanayamaOutput<Scalar>& out) noexcept {
    if (!all_finite(ref.pose) || !all_finite(pose)) return hold(out, Status::fault_invalid_input);
    return step_from_error(ref, tracking_error(ref.pose, pose), gains, dt, out);
  }

  /// The same from an already computed e_p = tracking_error(ref.pose, pose)
  /// (a caller that needs e_p itself saves a sincos). Real-time safe.
  Status step_from_error(const ReferenceSample<Scalar>& ref, const Vec3<Scalar>& error,
                         const KanayamaGains<Scalar>& gains, Scalar dt, KanayamaOutput<Scalar>& out) noexcept {
    if (!valid_dt(dt)) return hold(out, Status::fault_invalid_dt);
    if (!all_finite(error) || !is_finite(ref.v) || !is_finite(ref.omega) || !(gains.k_x > 0) || !(gains.k_y > 0) ||
        !(gains.k_theta > 0) || !is_finite(gains.k_x + gains.k_y + gains.k_theta))
      return hold(out, Status::fault_invalid_input);
    const Vec2<Scalar> unlimited = kanayama_law(error, ref.v, ref.omega, gains);
    // Finite but huge errors or gains can overflow (Inf, or Inf·0 = NaN).
    if (!all_finite(unlimited)) return hold(out, Status::fault_invalid_input);
    out.error = error;
    out.unlimited = unlimited;
    Status status = Status::ok;
    Vec2<Scalar> c = out.unlimited;
    const Vec2<Scalar> max_speed(limits_.v_max, limits_.omega_max);
    const Vec2<Scalar> max_step(limits_.accel_max * dt, limits_.alpha_max * dt);
    for (int i = 0; i < 2; ++i) {
      const Scalar lo = std::max(-max_speed[i], last_[i] - max_step[i]);
      const Scalar hi = std::min(max_speed[i], last_[i] + max_step[i]);
      const Scalar clipped = std::min(std::max(c[i], lo), hi);
      if (clipped != c[i]) status |= Status::command_limited;
      c[i] = clipped;
    }
    if (accel_lo_ > -std::numeric_limits<Scalar>::infinity() || accel_hi_ < std::numeric_limits<Scalar>::infinity()) {
      // The physical range, never beyond the speed limit nor outward of the
      // symmetric one (a range that excludes the last command's own rate
      // pulls towards it).
      const Scalar lo = std::max(-max_speed[0], last_[0] + accel_lo_ * dt);
      const Scalar hi = std::min(max_speed[0], last_[0] + accel_hi_ * dt);
      const Scalar clipped = lo <= hi ? std::min(std::max(c[0], lo), hi) : c[0];
      if (clipped != c[0]) status |= Status::traction_limited;
      c[0] = clipped;
    }
    out.command_rate = (c - last_) / dt;
    out.command = c;
    last_ = c;
    return status;
  }

  /// The limits it was built with.
  const VelocityLimits<Scalar>& limits() const noexcept { return limits_; }
  /// The last command [v_c, ω_c], from which the acceleration limit works.
  const Vec2<Scalar>& last_command() const noexcept { return last_; }

 private:
  Status hold(KanayamaOutput<Scalar>& out, Status s) noexcept {
    out.command = last_;
    out.command_rate.setZero();
    return s;
  }

  VelocityLimits<Scalar> limits_;
  Vec2<Scalar> last_ = Vec2<Scalar>::Zero();
  Scalar accel_lo_ = -std::numeric_limits<Scalar>::infinity(), accel_hi_ = std::numeric_limits<Scalar>::infinity();
};

}  // namespace backstep
