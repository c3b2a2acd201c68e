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
        dynamics_(params.robot, params.friction) {}

  /// ṡ = [v cos θ, v sin θ, ω, v̇, ω̇] with the motor torque τ plus the
  /// disturbance at time t. Real-time safe.
  PlantState<Scalar> derivative(Scalar t, const PlantState<Scalar>& s, const Vec2<Scalar>& motor_torque) const noexcept {
    const Vec2<Scalar> eta = s.template tail<2>();
    const Vec2<Scalar> acc = dynamics_.acceleration(eta, motor_torque + params_.disturbance.at(t));
    PlantState<Scalar> ds;
    ds << eta[0] * std::cos(s[2]), eta[0] * std::sin(s[2]), eta[1], acc[0], acc[1];
    return ds;
  }

  /// Advance `state` over [t, t + dt] with the motor torque held constant
  /// (zero-order hold), in `substeps` RK4 steps; θ is wrapped afterwards.
  /// Real-time safe. On a non-finite input or dt ≤ 0 the state is unchanged.
  Status step(PlantState<Scalar>& state, const Vec2<Scalar>& motor_torque, Scalar t, Scalar dt,
              int substeps) const noexcept {
    if (!valid_dt(dt) || substeps < 1) return Status::fault_invalid_dt;
    if (!all_finite(state) || !all_finite(motor_torque) || !is_finite(t)) return Status::fault_invalid_input;
    const auto f = [&](Scalar tt, const PlantState<Scalar>& s) noexcept { return derivative(tt, s, motor_torque); };
    PlantState<Scalar> next = rk4_integrate(f, t, state, dt, substeps);
    if (!all_finite(next)) return Status::fault_invalid_input;
    next[2] = wrap_angle(next[2]);
    state = next;
    return Status::ok;
  }

  const PlantParams<Scalar>& params() const noexcept { return params_; }
  const ReducedDynamics<Scalar>& dynamics() const noexcept { return dynamics_; }

 private:
  PlantParams<Scalar> params_;
  ReducedDynamics<Scalar> dynamics_;
};

}  // namespace backstep
