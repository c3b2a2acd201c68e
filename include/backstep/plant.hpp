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
    return derivative(t, s, std::cos(s[2]), std::sin(s[2]), motor_torque, dynamics_.input_acceleration(motor_torque));
  }

  /// Advance `state` over [t, t + dt] with the motor torque held constant
  /// (zero-order hold), in `substeps` classical RK4 steps; θ is wrapped
  /// afterwards. Real-time safe. On a non-finite input or dt ≤ 0 the state
  /// is unchanged.
  ///
  /// One sin θ, cos θ per period: every later stage and substep, whose
  /// heading differs from a known one by δ = O(h ω), gets its own by angle
  /// addition with Taylor series of sin δ and cos δ (exact to round-off for
  /// |δ| < 0.1, std::sin/cos beyond). Trigonometry was most of the cost;
  /// the carried cos, sin drift from cos θ, sin θ by a few ulp a period.
  /// M̄⁻¹ B̄ τ is also computed once, τ being held.
  Status step(PlantState<Scalar>& state, const Vec2<Scalar>& motor_torque, Scalar t, Scalar dt,
              int substeps) const noexcept {
    if (!valid_dt(dt) || substeps < 1) return Status::fault_invalid_dt;
    if (!all_finite(state) || !all_finite(motor_torque) || !is_finite(t)) return Status::fault_invalid_input;
    const Scalar h = dt / Scalar(substeps), half = h / Scalar(2);
    const Vec2<Scalar> u = dynamics_.input_acceleration(motor_torque);
    PlantState<Scalar> x = state;
    Scalar c = std::cos(x[2]), sn = std::sin(x[2]);
    for (int i = 0; i < substeps; ++i) {
      const Scalar ti = t + Scalar(i) * h;
      Scalar c2, s2;
      const PlantState<Scalar> k1 = derivative(ti, x, c, sn, motor_torque, u);
      const PlantState<Scalar> x2 = x + half * k1;
      rotate(c, sn, x2[2] - x[2], c2, s2);
      const PlantState<Scalar> k2 = derivative(ti + half, x2, c2, s2, motor_torque, u);
      const PlantState<Scalar> x3 = x + half * k2;
      rotate(c, sn, x3[2] - x[2], c2, s2);
      const PlantState<Scalar> k3 = derivative(ti + half, x3, c2, s2, motor_torque, u);
      const PlantState<Scalar> x4 = x + h * k3;
      rotate(c, sn, x4[2] - x[2], c2, s2);
      const PlantState<Scalar> k4 = derivative(ti + h, x4, c2, s2, motor_torque, u);
      const Scalar theta = x[2];
      x += (h / Scalar(6)) * (k1 + Scalar(2) * (k2 + k3) + k4);
      rotate(c, sn, x[2] - theta, c2, s2);
      c = c2;
      sn = s2;
    }
    if (!all_finite(x)) return Status::fault_invalid_input;
    x[2] = wrap_angle(x[2]);
    state = x;
    return Status::ok;
  }

  const PlantParams<Scalar>& params() const noexcept { return params_; }
  const ReducedDynamics<Scalar>& dynamics() const noexcept { return dynamics_; }

 private:
  /// ṡ with cos θ, sin θ given and u = M̄⁻¹ B̄ τ of the motor torque.
  PlantState<Scalar> derivative(Scalar t, const PlantState<Scalar>& s, Scalar cos_theta, Scalar sin_theta,
                                const Vec2<Scalar>& motor_torque, const Vec2<Scalar>& u) const noexcept {
    const Vec2<Scalar> eta = s.template tail<2>();
    // Without a disturbance skip its two sines: this runs 40 times a period.
    const Vec2<Scalar> acc =
        disturbed_ ? dynamics_.acceleration(eta, motor_torque + params_.disturbance.at(t))
                   : dynamics_.acceleration_from_input(eta, u);
    PlantState<Scalar> ds;
    ds << eta[0] * cos_theta, eta[0] * sin_theta, eta[1], acc[0], acc[1];
    return ds;
  }

  /// cos(θ + δ), sin(θ + δ) from cos θ, sin θ.
  static void rotate(Scalar c, Scalar s, Scalar d, Scalar& c_out, Scalar& s_out) noexcept {
    Scalar cd, sd;
    sin_cos(d, sd, cd);
    c_out = c * cd - s * sd;
    s_out = s * cd + c * sd;
  }

  PlantParams<Scalar> params_;
  ReducedDynamics<Scalar> dynamics_;
  bool disturbed_;
};

}  // namespace backstep
