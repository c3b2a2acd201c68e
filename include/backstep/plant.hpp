// Floor 3: the simulated robot: reduced dynamics, friction, torque
// disturbance and model uncertainty, integrated by fixed-step RK4.
//
// Plant state s = [x, y, θ, v, ω]. The plant's parameters are its own: a
// controller holds a separate, nominal RobotParams (model uncertainty is the
// difference between the two).
#pragma once

#include "backstep/dynamics.hpp"
#include "backstep/rk4.hpp"

namespace backstep {

/// Bounded additive torque disturbance on each wheel:
/// τ_d,i(t) = bias_i + amplitude_i sin(2π f t + phase_i).  |τ_d,i| ≤ |bias_i| + |amplitude_i|.
template <class Scalar>
struct TorqueDisturbance {
  Vec2<Scalar> bias = Vec2<Scalar>::Zero();       ///< [N m] right, left
  Vec2<Scalar> amplitude = Vec2<Scalar>::Zero();  ///< [N m]
  Scalar frequency = Scalar(0);                   ///< f [Hz]
  Vec2<Scalar> phase = Vec2<Scalar>::Zero();      ///< [rad]

  ParamError validate() const noexcept {
    ParamError e;
    for (int i = 0; i < 2; ++i) {
      if (!(e = check_finite(i == 0 ? "plant.disturbance.bias[0]" : "plant.disturbance.bias[1]", bias[i])).ok())
        return e;
      if (!(e = check_nonnegative(i == 0 ? "plant.disturbance.amplitude[0]" : "plant.disturbance.amplitude[1]",
                                  amplitude[i]))
               .ok())
        return e;
      if (!(e = check_finite(i == 0 ? "plant.disturbance.phase[0]" : "plant.disturbance.phase[1]", phase[i])).ok())
        return e;
    }
    return check_nonnegative("plant.disturbance.frequency", frequency);
  }

  /// False when the disturbance is identically zero.
  bool active() const noexcept { return (bias.array() != 0).any() || (amplitude.array() != 0).any(); }

  Vec2<Scalar> at(Scalar t) const noexcept {
    const Scalar wt = Scalar(2 * EIGEN_PI) * frequency * t;
    return Vec2<Scalar>(bias[0] + amplitude[0] * std::sin(wt + phase[0]),
                        bias[1] + amplitude[1] * std::sin(wt + phase[1]));
  }

  /// τ_d at t, t + Δ, t + 2Δ, …: each wheel's phasor e^{i(2πf t + φ)}
  /// turned by 2πfΔ per advance(), so only the first sample calls libm.
  /// Drifts from at() by about an ulp per advance. Real-time safe.
  class Sequence {
   public:
    Sequence() noexcept = default;  ///< identically zero
    Sequence(const TorqueDisturbance& d, Scalar t, Scalar delta) noexcept : bias_(d.bias), amplitude_(d.amplitude) {
      const Scalar wt = Scalar(2 * EIGEN_PI) * d.frequency * t;
      for (int i = 0; i < 2; ++i) sin_cos(wt + d.phase[i], sin_[i], cos_[i]);
      sin_cos(Scalar(2 * EIGEN_PI) * d.frequency * delta, sin_step_, cos_step_);
    }
    Vec2<Scalar> value() const noexcept { return bias_ + amplitude_.cwiseProduct(sin_); }
    void advance() noexcept {
      const Vec2<Scalar> s = sin_ * cos_step_ + cos_ * sin_step_;
      cos_ = cos_ * cos_step_ - sin_ * sin_step_;
      sin_ = s;
    }

   private:
    Vec2<Scalar> bias_ = Vec2<Scalar>::Zero(), amplitude_ = Vec2<Scalar>::Zero(), sin_ = Vec2<Scalar>::Zero(),
                 cos_ = Vec2<Scalar>::Ones();
    Scalar sin_step_ = Scalar(0), cos_step_ = Scalar(1);
  };
};

/// Everything that defines the simulated robot.
template <class Scalar>
struct PlantParams {
  RobotParams<Scalar> robot;
  WheelFriction<Scalar> friction;
  TorqueDisturbance<Scalar> disturbance;

  ParamError validate() const noexcept {
    ParamError e = robot.validate();
    if (!e.ok()) return e;
    if (!(e = friction.validate()).ok()) return e;
    return disturbance.validate();
  }
};

template <class Scalar>
using PlantState = Vec5<Scalar>;  ///< [x, y, θ, v, ω]

template <class Scalar>
class Plant {
 public:
  explicit Plant(const PlantParams<Scalar>& params = {})
      : params_((throw_if_invalid(params.validate()), params)),
        dynamics_(params.robot, params.friction),
        disturbed_(params.disturbance.active()) {}

  /// ṡ = [v cos θ, v sin θ, ω, v̇, ω̇] with the motor torque τ plus the
  /// disturbance at time t. Real-time safe.
  PlantState<Scalar> derivative(Scalar t, const PlantState<Scalar>& s, const Vec2<Scalar>& motor_torque) const noexcept {
    // sincos first: then no result is live across the call (12 % faster).
    const Scalar c = std::cos(s[2]), sn = std::sin(s[2]);
    const Vec2<Scalar> eta = s.template tail<2>();
    const Vec2<Scalar> acc = disturbed_ ? dynamics_.acceleration(eta, motor_torque + params_.disturbance.at(t))
                                        : dynamics_.acceleration(eta, motor_torque);
    PlantState<Scalar> ds;
    ds << eta[0] * c, eta[0] * sn, eta[1], acc[0], acc[1];
    return ds;
  }

  /// Advance `state` over [t, t + dt] with the motor torque held constant
  /// (zero-order hold), in `substeps` classical RK4 steps; θ is wrapped
  /// afterwards. Real-time safe. On a non-finite input or dt ≤ 0 the state
  /// is unchanged.
  ///
  /// The same RK4 as `rk4_integrate` on `derivative`, arranged for speed:
  /// - η = [v, ω] does not depend on the pose, so each substep integrates η
  ///   first; the stage headings then follow from the stage ω's, and the
  ///   four rotations of a substep depend only on its start heading, not on
  ///   each other (the processor overlaps them; one chain of stages through
  ///   the trigonometry was most of the time).
  /// - One sin θ, cos θ per period: a stage heading differs from the
  ///   substep's start by δ = O(h ω), and gets its cos, sin by angle addition
  ///   with the series of `sin_cos` (no libm call); the carried cos, sin
  ///   drift from cos θ, sin θ by a few ulp a period.
  /// - M̄⁻¹ B̄ τ once, τ being held; with a disturbance, once per stage
  ///   time, its samples from `TorqueDisturbance::Sequence` (three sincos a
  ///   period instead of 60 sines).
  Status step(PlantState<Scalar>& state, const Vec2<Scalar>& motor_torque, Scalar t, Scalar dt,
              int substeps) const noexcept {
    if (!valid_dt(dt) || substeps < 1) return Status::fault_invalid_dt;
    if (!all_finite(state) || !all_finite(motor_torque) || !is_finite(t)) return Status::fault_invalid_input;
    const Scalar h = dt / Scalar(substeps), half = h / Scalar(2), sixth = h / Scalar(6);
    // u = M̄⁻¹ B̄ (τ + τ_d) at the stage times t + j h/2; without a
    // disturbance one u serves the whole period.
    typename TorqueDisturbance<Scalar>::Sequence disturbance;
    if (disturbed_) disturbance = {params_.disturbance, t, half};
    const auto input = [&]() noexcept {
      return dynamics_.input_acceleration(Vec2<Scalar>(motor_torque + disturbance.value()));
    };
    const auto next_input = [&]() noexcept {
      disturbance.advance();
      return input();
    };
    const Vec2<Scalar> held = input();
    Vec2<Scalar> u1 = held;  // a substep's end is the next one's start
    Vec2<Scalar> position = state.template head<2>(), eta = state.template tail<2>();
    Scalar theta = state[2];
    HeadingRotation<Scalar> heading = HeadingRotation<Scalar>::of(theta);
    for (int i = 0; i < substeps; ++i) {
      const Vec2<Scalar> u2 = disturbed_ ? next_input() : held;
      const Vec2<Scalar> u4 = disturbed_ ? next_input() : held;
      const Vec2<Scalar> a1 = dynamics_.acceleration_from_input(eta, u1);
      const Vec2<Scalar> eta2 = eta + half * a1;
      const Vec2<Scalar> a2 = dynamics_.acceleration_from_input(eta2, u2);
      const Vec2<Scalar> eta3 = eta + half * a2;
      const Vec2<Scalar> a3 = dynamics_.acceleration_from_input(eta3, u2);
      const Vec2<Scalar> eta4 = eta + h * a3;
      const Vec2<Scalar> a4 = dynamics_.acceleration_from_input(eta4, u4);
      // Stage headings θ + δ.
      const HeadingRotation<Scalar> h2 = heading.plus(half * eta[1]), h3 = heading.plus(half * eta2[1]),
                                    h4 = heading.plus(h * eta3[1]);
      const Scalar dtheta = sixth * (eta[1] + Scalar(2) * (eta2[1] + eta3[1]) + eta4[1]);
      position += sixth * (eta[0] * direction(heading) + Scalar(2) * (eta2[0] * direction(h2) + eta3[0] * direction(h3)) +
                           eta4[0] * direction(h4));
      eta += sixth * (a1 + Scalar(2) * (a2 + a3) + a4);
      theta += dtheta;
      heading = heading.plus(dtheta);
      u1 = u4;
    }
    PlantState<Scalar> x;
    x << position[0], position[1], wrap_angle(theta), eta[0], eta[1];
    if (!all_finite(x)) return Status::fault_invalid_input;
    state = x;
    return Status::ok;
  }

  const PlantParams<Scalar>& params() const noexcept { return params_; }
  const ReducedDynamics<Scalar>& dynamics() const noexcept { return dynamics_; }

 private:
  static Vec2<Scalar> direction(const HeadingRotation<Scalar>& r) noexcept { return Vec2<Scalar>(r.c, r.s); }

  PlantParams<Scalar> params_;
  ReducedDynamics<Scalar> dynamics_;
  bool disturbed_;
};

}  // namespace backstep
