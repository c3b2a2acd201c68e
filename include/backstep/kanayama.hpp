// Floor 2: Kanayama's back-stepping kinematic controller (Kanayama et al.,
// ICRA 1990; paper eqs. 11–15), with the speed and acceleration limits any
// real base has.
//
//   e_p = T_e(θ)(q_r − q), e_θ wrapped
//   v_c = v_r cos e_θ + K_x e_x
//   ω_c = ω_r + v_r K_y e_y + |v_r| K_θ sin e_θ
//
// |v_r| in the heading term is the reverse form (docs/theory.md section 6.2): with
// V = ½(e_x² + e_y²) + (1 − cos e_θ)/K_y the error dynamics give
// V̇ = −K_x e_x² − (v_r K_θ/K_y) sin² e_θ for the paper's v_r K_θ sin e_θ,
// which grows for v_r < 0; with |v_r| it is −K_x e_x² − (|v_r| K_θ/K_y)
// sin² e_θ ≤ 0 for both signs. For v_r ≥ 0 it is the paper's law, bit for bit.
//
// When the reference holds a pose (ReferenceSample::at_rest) every term
// but K_x e_x vanishes with v_r, so the controller switches to the polar
// posture law of Aicardi, Casalino, Bicchi and Balestrino ("Closed loop
// steering of unicycle-like vehicles via Lyapunov techniques", IEEE RAM
// 2(1), 1995), on ρ = |(e_x, e_y)|, α = atan2(e_y, e_x) (the goal seen from
// the robot's heading) and ψ = α − e_θ (the robot seen from the goal's):
//   v_c = k_ρ ρ cos α,   ω_c = k_α α + k_ρ (sin α cos α / α)(α + h ψ)
// V = ½(ρ² + α² + h ψ²) gives V̇ = −k_ρ cos²α ρ² − k_α α² ≤ 0: the pose,
// heading included, converges, and α² + h ψ² never grows, so the law never
// reaches ψ = ±π, where it would be discontinuous. It is smooth everywhere
// but at ρ = 0 and converges exponentially (the smooth time-varying laws,
// Samson's or Pomet's, converge as t^(-1/2) and oscillate). Backwards goals
// use the same law on the mirrored robot (heading + π, v_c → −v_c); the
// direction that makes V smaller is chosen when the rest begins and kept
// until the reference moves, and within the goal tolerance the command is
// zero until the error leaves twice that tolerance: no switching back and
// forth at either switch.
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
  Scalar jerk_max = std::numeric_limits<Scalar>::infinity();          ///< |v̈_c| [m/s³]
  Scalar angular_jerk_max = std::numeric_limits<Scalar>::infinity();  ///< |ω̈_c| [rad/s³]

  /// Whether either jerk limit is finite.
  bool jerk_limited() const noexcept {
    return jerk_max < std::numeric_limits<Scalar>::infinity() || angular_jerk_max < std::numeric_limits<Scalar>::infinity();
  }

  /// The first limit that is not finite and > 0, or no error.
  ParamError validate() const noexcept {
    const auto pos_or_inf = [](const char* key, Scalar v) -> ParamError {
      return (v > Scalar(0) && !std::isnan(v)) ? ParamError{} : ParamError{key, double(v), "> 0 (or .inf for no limit)"};
    };
    ParamError e;
    if (!(e = pos_or_inf("controller.limits.v_max", v_max)).ok()) return e;
    if (!(e = pos_or_inf("controller.limits.omega_max", omega_max)).ok()) return e;
    if (!(e = pos_or_inf("controller.limits.accel_max", accel_max)).ok()) return e;
    if (!(e = pos_or_inf("controller.limits.jerk_max", jerk_max)).ok()) return e;
    if (!(e = pos_or_inf("controller.limits.angular_jerk_max", angular_jerk_max)).ok()) return e;
    return pos_or_inf("controller.limits.alpha_max", alpha_max);
  }
};

/// The posture law of the file comment (controller.posture.*).
template <class Scalar>
struct PostureGains {
  Scalar k_rho = Scalar(1);    ///< k_ρ [1/s]: the distance's decay rate (with α = 0)
  Scalar k_alpha = Scalar(3);  ///< k_α [1/s]
  Scalar k_psi = Scalar(2);    ///< h [-]: weight of the approach direction ψ
  Scalar position_tolerance = Scalar(0.003);  ///< ρ [m] within which (with the heading) the goal is reached
  Scalar heading_tolerance = Scalar(0.005);   ///< |e_θ| [rad] within which (with ρ) the goal is reached

  /// The first invalid gain, naming its key.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.posture.k_rho", k_rho)).ok()) return e;
    if (!(e = check_positive("controller.posture.k_alpha", k_alpha)).ok()) return e;
    if (!(e = check_positive("controller.posture.k_psi", k_psi)).ok()) return e;
    if (!(e = check_positive("controller.posture.position_tolerance", position_tolerance)).ok()) return e;
    return check_positive("controller.posture.heading_tolerance", heading_tolerance);
  }
};

/// The polar coordinates of the posture law for driving direction d = ±1
/// (−1: the mirrored robot, backwards): [ρ, α, ψ].
template <class Scalar>
Vec3<Scalar> posture_coordinates(const Vec3<Scalar>& e, Scalar d) noexcept {
  const Scalar ex = d * e[0], ey = d * e[1];
  const Scalar rho = std::sqrt(ex * ex + ey * ey);
  const Scalar alpha = rho > Scalar(0) ? std::atan2(ey, ex) : Scalar(0);
  return Vec3<Scalar>(rho, alpha, wrap_angle(alpha - e[2]));
}

/// V = ½(ρ² + α² + h ψ²) of the posture law.
template <class Scalar>
Scalar posture_lyapunov(const Vec3<Scalar>& polar, Scalar k_psi) noexcept {
  return Scalar(0.5) * (polar[0] * polar[0] + polar[1] * polar[1] + k_psi * polar[2] * polar[2]);
}

/// Aicardi et al.'s law: [v_c, ω_c] towards the pose e_p describes, driving
/// in direction d (+1 forwards, −1 backwards). Real-time safe.
template <class Scalar>
Vec2<Scalar> posture_law(const Vec3<Scalar>& e, Scalar d, const PostureGains<Scalar>& g) noexcept {
  const Vec3<Scalar> p = posture_coordinates(e, d);
  const Scalar rho = p[0], alpha = p[1], psi = p[2];
  const Scalar s = std::sin(alpha), c = std::cos(alpha);
  // sin α / α → 1 as α → 0 (and a pure turn when ρ = 0: α = 0, ψ = −e_θ).
  const Scalar sinc = std::abs(alpha) > Scalar(1e-4) ? s / alpha : Scalar(1) - alpha * alpha / Scalar(6);
  const Scalar v = g.k_rho * rho * c;
  const Scalar omega = g.k_alpha * alpha + g.k_rho * sinc * c * (alpha + g.k_psi * psi);
  return Vec2<Scalar>(d * v, omega);
}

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
  // v_r (K_y e_y ± K_θ sin e_θ) = v_r K_y e_y + |v_r| K_θ sin e_θ; forwards the paper's expression exactly.
  const Scalar heading = v_r < Scalar(0) ? -(k.k_theta * s) : k.k_theta * s;
  return Vec2<Scalar>(v_r * c + k.k_x * e[0], omega_r + v_r * (k.k_y * e[1] + heading));
}

/// What one step of the kinematic law computed.
template <class Scalar>
struct KanayamaOutput {
  Vec3<Scalar> error = Vec3<Scalar>::Zero();        ///< e_p = [e_x, e_y, e_θ]
  Vec2<Scalar> command = Vec2<Scalar>::Zero();      ///< [v_c, ω_c] after limits
  Vec2<Scalar> unlimited = Vec2<Scalar>::Zero();    ///< [v_c, ω_c] before limits
  Vec2<Scalar> command_rate = Vec2<Scalar>::Zero(); ///< [v̇_c, ω̇_c] over this period (feed-forward)
};

/// The kinematic controller with its state: the last command and its rate,
/// which the acceleration and jerk limits work from, and the posture law's
/// mode while the reference is at rest.
template <class Scalar>
class KanayamaController {
 public:
  /// Validates limits and posture gains (throws InvalidParameter).
  explicit KanayamaController(const VelocityLimits<Scalar>& limits = {}, const PostureGains<Scalar>& posture = {})
      : limits_(limits), posture_(posture) {
    throw_if_invalid(limits.validate());
    throw_if_invalid(posture.validate());
  }

  /// Start the rate limiter from a known command (e.g. the measured velocity), at rest.
  void reset(const Vec2<Scalar>& last_command = Vec2<Scalar>::Zero()) noexcept {
    last_ = last_command;
    rate_.setZero();
    resting_ = false;
    arrived_ = false;
  }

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
    Status status = Status::ok;
    Vec2<Scalar> unlimited;
    bool rest_now = resting_, arrived_now = arrived_;
    Scalar direction_now = direction_;
    if (ref.at_rest) {
      status |= Status::posture;
      if (!rest_now) {  // the rest begins: the direction with the smaller V, kept while it lasts
        const Scalar vf = posture_lyapunov(posture_coordinates(error, Scalar(1)), posture_.k_psi);
        const Scalar vb = posture_lyapunov(posture_coordinates(error, Scalar(-1)), posture_.k_psi);
        direction_now = vb < vf ? Scalar(-1) : Scalar(1);
        rest_now = true;
        arrived_now = false;
      }
      // The law keeps α within ±π/2 in continuous time, but a robot that
      // arrives with speed can overshoot the goal: once it lies well behind
      // (|α| > 2π/3) the other direction has |α| < π/3, so the robot backs
      // up instead of turning round on the spot; the margin keeps it from
      // switching back.
      else if (std::abs(posture_coordinates(error, direction_now)[1]) > Scalar(2.0943951023931957))
        direction_now = -direction_now;
      const Scalar rho = std::sqrt(error[0] * error[0] + error[1] * error[1]);
      const Scalar heading = std::abs(error[2]);
      if (rho < posture_.position_tolerance && heading < posture_.heading_tolerance) arrived_now = true;
      else if (rho > Scalar(2) * posture_.position_tolerance || heading > Scalar(2) * posture_.heading_tolerance)
        arrived_now = false;
      unlimited = arrived_now ? Vec2<Scalar>::Zero() : posture_law(error, direction_now, posture_);
    } else {
      rest_now = arrived_now = false;
      unlimited = kanayama_law(error, ref.v, ref.omega, gains);
    }
    // Finite but huge errors or gains can overflow (Inf, or Inf·0 = NaN).
    if (!all_finite(unlimited)) return hold(out, Status::fault_invalid_input);
    status |= apply_limits(unlimited, error, dt, out);
    resting_ = rest_now;
    arrived_ = arrived_now;
    direction_ = direction_now;
    return status;
  }

  /// The speed, acceleration and jerk limits alone, on the unlimited [v_c, ω_c]
  /// of any kinematic law (pure pursuit, an MPC's command); `error` is only
  /// reported in `out`. Real-time safe; a non-finite command or a bad dt
  /// holds the last command and changes nothing.
  Status limit(const Vec2<Scalar>& unlimited, const Vec3<Scalar>& error, Scalar dt,
               KanayamaOutput<Scalar>& out) noexcept {
    if (!valid_dt(dt)) return hold(out, Status::fault_invalid_dt);
    if (!all_finite(unlimited)) return hold(out, Status::fault_invalid_input);
    return apply_limits(unlimited, error, dt, out);
  }

  /// The limits it was built with.
  const VelocityLimits<Scalar>& limits() const noexcept { return limits_; }
  /// The posture law's gains and goal tolerance.
  const PostureGains<Scalar>& posture_gains() const noexcept { return posture_; }
  /// The last command [v_c, ω_c], from which the acceleration limit works.
  const Vec2<Scalar>& last_command() const noexcept { return last_; }
  /// [v̇_c, ω̇_c] of the last step (what the jerk limit works from).
  const Vec2<Scalar>& last_command_rate() const noexcept { return rate_; }
  /// While the reference rests: the posture law's direction (+1 forwards, −1 backwards), else 0.
  Scalar posture_direction() const noexcept { return resting_ ? direction_ : Scalar(0); }
  /// While the reference rests: whether the goal tolerance has been reached.
  bool arrived() const noexcept { return arrived_; }

 private:
  // The limits on an already checked command (finite, dt valid).
  Status apply_limits(const Vec2<Scalar>& unlimited, const Vec3<Scalar>& error, Scalar dt,
                      KanayamaOutput<Scalar>& out) noexcept {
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
    if (limits_.jerk_limited()) status |= limit_jerk(c, unlimited, dt);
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
    rate_ = out.command_rate;
    return status;
  }

  Status hold(KanayamaOutput<Scalar>& out, Status s) noexcept {
    out.command = last_;
    out.command_rate.setZero();
    return s;
  }

  // The jerk limit on top of the speed and acceleration limits, per axis:
  // the rate r = (c − last)/dt moves by at most j dt a period, and towards
  // the target u (c within the speed limit) it stays below the rate from
  // which a jerk-limited stop lands on u (the unlimited command within the
  // speed limit), r_stop(Δ) = min(j dt (√(¼ + 2Δ/(j dt²)) − ½), Δ/dt)
  // (r = m j dt, then (m − 1) j dt, ..., covers j dt² m(m + 1)/2), so it never
  // overshoots u nor the speed limit while u holds still. The speed and acceleration limits stay
  // hard: should a changed target make them conflict, they win.
  Status limit_jerk(Vec2<Scalar>& c, const Vec2<Scalar>& unlimited, Scalar dt) noexcept {
    Status status = Status::ok;
    const Vec2<Scalar> jerk(limits_.jerk_max, limits_.angular_jerk_max);
    const Vec2<Scalar> max_speed(limits_.v_max, limits_.omega_max);
    const Vec2<Scalar> max_rate(limits_.accel_max, limits_.alpha_max);
    for (int i = 0; i < 2; ++i) {
      if (!(jerk[i] < std::numeric_limits<Scalar>::infinity())) continue;
      const Scalar jdt = jerk[i] * dt;
      const auto stop_rate = [&](Scalar room) noexcept {
        if (!(room > Scalar(0))) return Scalar(0);
        return std::min(jdt * (std::sqrt(Scalar(0.25) + Scalar(2) * room / (jdt * dt)) - Scalar(0.5)), room / dt);
      };
      const Scalar target = std::min(std::max(unlimited[i], -max_speed[i]), max_speed[i]);
      Scalar r = (target - last_[i]) / dt;
      if (target >= last_[i]) r = std::min(r, stop_rate(target - last_[i]));
      else r = std::max(r, -stop_rate(last_[i] - target));
      r = std::min(r, stop_rate(max_speed[i] - last_[i]));
      r = std::max(r, -stop_rate(max_speed[i] + last_[i]));
      r = std::min(std::max(r, rate_[i] - jdt), rate_[i] + jdt);
      r = std::min(std::max(r, -max_rate[i]), max_rate[i]);
      const Scalar next = std::min(std::max(last_[i] + r * dt, -max_speed[i]), max_speed[i]);
      if (next != c[i]) status |= Status::command_limited;
      c[i] = next;
    }
    return status;
  }

  VelocityLimits<Scalar> limits_;
  PostureGains<Scalar> posture_;
  Vec2<Scalar> last_ = Vec2<Scalar>::Zero();
  Vec2<Scalar> rate_ = Vec2<Scalar>::Zero();
  Scalar accel_lo_ = -std::numeric_limits<Scalar>::infinity(), accel_hi_ = std::numeric_limits<Scalar>::infinity();
  Scalar direction_ = Scalar(1);
  bool resting_ = false, arrived_ = false;
};

}  // namespace backstep
