// Floor 2: how hard the wheels may push before the robot pops a wheelie,
// tips onto its caster or spins its wheels (docs/theory.md
// 11.6).
//
// Side view of the robot: the wheels touch the floor under the axle
// midpoint A, the caster at c ahead of A (c < 0: behind), the chassis's
// centre of mass C is d ahead of A and h above the axle. The caster rolls
// freely (no horizontal force); the wheels carry the traction force F and
// the normal force N_w, the caster the normal force N_c. With the summed
// motor torque τ = τ_R + τ_L acting on the wheels, −τ acts back on the
// chassis about the axle. No pitch motion (all supports on the floor), so
// the chassis's moments about the axle balance:
//
//   m_c g d − c N_c − τ − m_c h a_C = 0,   a_C = v̇ − d ω²  (C's forward acceleration)
//
// and the whole robot's vertical and longitudinal balances give
//
//   N_w = m g − N_c,   F = m v̇ − m_c d ω²   (Newton–Euler, dynamics.hpp)
//
// with v̇ from the reduced dynamics, M_v v̇ = τ/R + m_c d ω². Every support
// stays on the floor and the wheels do not slip while
//
//   N_c ≥ 0,  N_w ≥ 0,  |F| ≤ μ N_w.
//
// All four are affine in τ at a given ω, so together they bound τ to an
// interval [τ_lo, τ_hi] (default robot, ω = 0: −8.5 ≤ τ ≤ 8.3 N m; forward
// the caster lifts at m_c g d, braking the unloaded wheels slip). Viscous
// wheel friction is left out (the controller's nominal robot has none; it
// only lowers |v̇|). A turn asks for a torque *difference*, which the sum
// does not bound: each wheel also keeps its own torque within its share of
// the traction, |τ_i| ≤ μ R N_w/2 (the wheels load equally; the roll's load
// transfer in turns and lateral slip are not modelled), with N_w taken at
// the smaller of the sum and 0, where it is least over every scaling of the
// pair towards zero (N_w grows with τ). Without it the paper's rectangle
// asks for 10 N m on one wheel at its corners where the floor gives 6.8.
// Real-time safe except the constructor.
#pragma once

#include "backstep/dynamics.hpp"

namespace backstep {

/// A closed interval of the summed wheel torque τ_R + τ_L [N m].
template <class Scalar>
struct TorqueSumRange {
  /// the lowest sum [N m]
  Scalar lo = -std::numeric_limits<Scalar>::infinity();
  /// the highest sum [N m]
  Scalar hi = std::numeric_limits<Scalar>::infinity();

  /// True when tau lies in [lo, hi].
  bool contains(Scalar tau) const noexcept { return tau >= lo && tau <= hi; }
};

/// The support forces of the file comment [N].
template <class Scalar>
struct SupportForces {
  Scalar caster_normal;  ///< N_c
  Scalar wheel_normal;   ///< N_w, both wheels together
  Scalar traction;       ///< F, both wheels together, + forward
};

/// The traction and tipping limits of the nominal robot: what summed torque and forward acceleration
/// its supports allow.
template <class Scalar>
class TractionLimits {
 public:
  static constexpr Scalar kGravity = Scalar(9.81);  ///< g [m/s²]

  /// Validates the robot and that it can stand on its supports at rest
  /// (0 ≤ N_c ≤ m g at τ = 0: the centre of mass between the axle and the
  /// caster); throws InvalidParameter otherwise.
  explicit TractionLimits(const RobotParams<Scalar>& r) : r_((throw_if_invalid(r.validate()), r)) {
    const ReducedDynamics<Scalar> dyn(r);
    M_v_ = dyn.mass_matrix()(0, 0);
    const SupportForces<Scalar> rest = forces(Scalar(0), Scalar(0), Scalar(0));
    if (!(rest.caster_normal >= Scalar(0)) || !(rest.wheel_normal >= Scalar(0)))
      throw_if_invalid({"robot.caster_offset", double(r.caster_offset),
                        "a caster on the same side of the axle as the centre of mass (robot.com_offset) and "
                        "beyond it: otherwise the robot cannot stand on its wheels and caster"});
  }

  /// N_c, N_w and F for the summed motor torque τ, turn rate ω and the
  /// robot's forward acceleration v̇ (from the dynamics, or measured).
  SupportForces<Scalar> forces(Scalar torque_sum, Scalar omega, Scalar v_dot) const noexcept {
    const Scalar m = r_.total_mass(), mc = r_.chassis_mass, d = r_.com_offset;
    const Scalar a_com = v_dot - d * omega * omega;
    const Scalar caster = (mc * kGravity * d - torque_sum - mc * r_.com_height * a_com) / r_.caster_offset;
    return {caster, m * kGravity - caster, m * v_dot - mc * d * omega * omega};
  }

  /// v̇ of the nominal reduced dynamics for τ at ω (no friction).
  Scalar forward_acceleration(Scalar torque_sum, Scalar omega) const noexcept {
    return (torque_sum / r_.wheel_radius + r_.chassis_mass * r_.com_offset * omega * omega) / M_v_;
  }

  /// The τ_R + τ_L that keeps every support on the floor and the wheels
  /// from slipping at turn rate ω. Where no τ does (a turn fast enough to
  /// tip the robot whatever it does), the interval shrinks to the τ that
  /// violates the constraints least.
  TorqueSumRange<Scalar> range(Scalar omega) const noexcept {
    // Each constraint as g(τ) = a τ + b ≥ 0, from forces() at τ = 0 and 1.
    const SupportForces<Scalar> f0 = forces(Scalar(0), omega, forward_acceleration(Scalar(0), omega));
    const SupportForces<Scalar> f1 = forces(Scalar(1), omega, forward_acceleration(Scalar(1), omega));
    const Scalar mu = r_.friction_coefficient;
    const Scalar a[4] = {f1.caster_normal - f0.caster_normal, f1.wheel_normal - f0.wheel_normal,
                         mu * (f1.wheel_normal - f0.wheel_normal) - (f1.traction - f0.traction),
                         mu * (f1.wheel_normal - f0.wheel_normal) + (f1.traction - f0.traction)};
    const Scalar b[4] = {f0.caster_normal, f0.wheel_normal, mu * f0.wheel_normal - f0.traction,
                         mu * f0.wheel_normal + f0.traction};
    TorqueSumRange<Scalar> out;
    for (int i = 0; i < 4; ++i) {
      if (a[i] > Scalar(0)) out.lo = std::max(out.lo, -b[i] / a[i]);
      if (a[i] < Scalar(0)) out.hi = std::min(out.hi, -b[i] / a[i]);
    }
    if (out.lo > out.hi) out.lo = out.hi = (out.lo + out.hi) / Scalar(2);
    return out;
  }

  /// The largest |τ| on one wheel [N m] that its share of the traction
  /// carries, μ R N_w/2, with N_w at the summed torque min(τ_sum, 0) and
  /// turn rate ω (the file comment); 0 where the wheels would leave the floor.
  Scalar wheel_torque_limit(Scalar torque_sum, Scalar omega) const noexcept {
    const Scalar tau = std::min(torque_sum, Scalar(0));
    const Scalar n_w = forces(tau, omega, forward_acceleration(tau, omega)).wheel_normal;
    return r_.friction_coefficient * r_.wheel_radius * std::max(n_w, Scalar(0)) / Scalar(2);
  }

  /// The robot whose limits these are.
  const RobotParams<Scalar>& robot() const noexcept { return r_; }

 private:
  RobotParams<Scalar> r_;
  Scalar M_v_ = Scalar(1);
};

/// Scale a torque pair by one factor (its ratio, so the curvature it asks
/// for, is kept) so that its sum lies in `range`. Real-time safe.
template <class Scalar>
Vec2<Scalar> limit_torque_sum(const Vec2<Scalar>& tau, const TorqueSumRange<Scalar>& range, bool* limited) noexcept {
  const Scalar sum = tau[0] + tau[1];
  *limited = !range.contains(sum);
  if (!*limited) return tau;
  const Scalar target = sum > range.hi ? range.hi : range.lo;
  // sum ≠ 0 here unless the range excludes 0, where no scaling helps:
  // shift both wheels equally instead (the turn is kept, not the ratio).
  if (sum != Scalar(0) && target / sum > Scalar(0)) return tau * (target / sum);
  return tau + Vec2<Scalar>::Constant((target - sum) / Scalar(2));
}

/// The `controller.limits.physical` switch and the nominal robot whose
/// limits it applies.
template <class Scalar>
struct PhysicalLimits {
  /// whether the limits apply (off by default)
  bool enabled = false;
  RobotParams<Scalar> robot;  ///< the controller's nominal robot (its supports and friction)

  /// The robot's error when enabled, or no error.
  ParamError validate() const noexcept { return enabled ? robot.validate() : ParamError{}; }
};

/// What a torque loop does with the physical limits each period: bound
/// v̇_c at the measured ω before the kinematic law, and clip the summed
/// torque after the torque law (keeping the curvature). Does nothing when
/// disabled. Real-time safe after construction (which throws when the
/// robot cannot stand on its supports).
template <class Scalar>
class PhysicalLimiter {
 public:
  /// The limits of p.robot when p.enabled (throws InvalidParameter when it cannot stand on its supports).
  explicit PhysicalLimiter(const PhysicalLimits<Scalar>& p)
      : enabled_(p.enabled), limits_(p.enabled ? p.robot : RobotParams<Scalar>{}) {}

  /// True when the limits apply.
  bool enabled() const noexcept { return enabled_; }

  /// The torque range at turn rate ω, remembered for clip(); and the v̇_c
  /// range it allows, [lo, hi] (±inf when disabled).
  Vec2<Scalar> acceleration_range(Scalar omega) noexcept {
    if (!enabled_) return Vec2<Scalar>(-std::numeric_limits<Scalar>::infinity(), std::numeric_limits<Scalar>::infinity());
    range_ = limits_.range(omega);
    omega_ = omega;
    return Vec2<Scalar>(limits_.forward_acceleration(range_.lo, omega), limits_.forward_acceleration(range_.hi, omega));
  }

  /// τ with its sum within the range of the last acceleration_range(), and
  /// then each wheel within its traction (TractionLimits::wheel_torque_limit),
  /// both wheels scaled by one factor so the curvature is kept.
  Vec2<Scalar> clip(const Vec2<Scalar>& tau, Status& status) const noexcept {
    if (!enabled_) return tau;
    bool limited = false;
    Vec2<Scalar> out = limit_torque_sum(tau, range_, &limited);
    const Scalar wheel_max = limits_.wheel_torque_limit(out[0] + out[1], omega_);
    const Scalar peak = std::max(std::abs(out[0]), std::abs(out[1]));
    if (peak > wheel_max) {
      out *= wheel_max / peak;
      out = out.cwiseMax(-wheel_max).cwiseMin(wheel_max);  // the product may round one ulp above
      limited = true;
    }
    if (limited) status |= Status::traction_limited;
    return out;
  }

  /// The limits applied.
  const TractionLimits<Scalar>& limits() const noexcept { return limits_; }

 private:
  bool enabled_;
  TractionLimits<Scalar> limits_;
  TorqueSumRange<Scalar> range_;
  Scalar omega_ = Scalar(0);
};

}  // namespace backstep
