// Floor 3: the direct model, a SigmoidNet that learns the robot online
// (paper section V; docs/theory.md sections 8.2 and 9) and provides the
// sensitivity G = T_e ∂q/∂v_c for the gain tuner from its analytic Jacobian.
//
// What it learns: the pose increment over one control period in the robot
// frame at the period's start, Δq = T_e(θ_k)(q_{k+1} − q_k) (Δθ wrapped),
// from x = [v_c, ω_c, v, ω]: the commands applied over the period and the
// velocity measured at its start. Because T_e is already applied, G is the
// network's Jacobian in its first two inputs, back in physical units.
//
// Normalisation (so every input and output is O(1)):
//   x̃ = [v_c/v_s, ω_c/ω_s, v/v_s, ω/ω_s]
//   ỹ = [Δx/(v_s T), Δy/(v_s ω_s T²/2), Δθ/(ω_s T)]
// with v_s, ω_s the speed scales (default: the command limits).
#pragma once

#include "backstep/kinematics.hpp"
#include "backstep/plant.hpp"
#include "backstep/sigmoid_net.hpp"

namespace backstep {

/// What the direct model learns with and how its outputs are scaled (the `controller.direct_model.*` keys).
template <class Scalar>
struct DirectModelParams {
  std::uint64_t seed = 1;          ///< weight initialisation
  Scalar init_scale = Scalar(0);   ///< uniform ±scale; 0 = Xavier-like 1/√fan_in
  TrainOptions<Scalar> training{Scalar(0.05), Scalar(0), Scalar(0), Scalar(0)};  ///< online SGD
  Scalar speed_scale = Scalar(1.5);  ///< v_s [m/s]
  Scalar turn_scale = Scalar(4);     ///< ω_s [rad/s]
  bool online = true;                ///< train every period (off: a frozen, pre-trained model)
  /// Periods before its Jacobian is used: until then the tuner holds the
  /// gains (a random network's Jacobian would steer them anywhere).
  int warmup_periods = 100;
  /// [δx, δy, δθ] [m, m, rad] of the one-period increment: online learning
  /// is scaled by max(0, 1 − 1/ρ), ρ = ‖(Δx_err/δx, Δy_err/δy, Δθ_err/δθ)‖,
  /// so prediction errors the size of the measurement noise teach nothing
  /// (an increment of noisy poses is mostly noise: √2 · 5 mm per sample
  /// against 5 mm of travel at 0.5 m/s; about 3 √2 σ suits); 0 = off.
  Vec3<Scalar> dead_zone = Vec3<Scalar>::Zero();

  /// The first parameter out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e = training.validate();
    if (!e.ok()) return {"controller.direct_model.learning_rate", e.value, e.expected};
    if (!(e = check_nonnegative("controller.direct_model.init_scale", init_scale)).ok()) return e;
    if (!(e = check_positive("controller.direct_model.speed_scale", speed_scale)).ok()) return e;
    if (!(e = check_positive("controller.direct_model.turn_scale", turn_scale)).ok()) return e;
    if (warmup_periods < 0) return {"controller.direct_model.warmup_periods", double(warmup_periods), ">= 0"};
    for (int i = 0; i < 3; ++i)
      if (!(e = check_nonnegative(i == 0   ? "controller.direct_model.dead_zone[0]"
                                  : i == 1 ? "controller.direct_model.dead_zone[1]"
                                           : "controller.direct_model.dead_zone[2]",
                                  dead_zone[i]))
               .ok())
        return e;
    return {};
  }
};

/// A network of `Hidden` sigmoid units learning Δq online. Satisfies the
/// Source concept of adaptive_controller.hpp.
template <class Scalar, int Hidden = 10>
class DirectModel {
 public:
  /// The network: input [v_c/v_s, ω_c/ω_s, v/v_s, ω/ω_s], output the normalised increment.
  using Net = SigmoidNet<Scalar, 4, Hidden, 3, OutputKind::linear>;

  /// Validates p (throws InvalidParameter) and draws the initial weights from p.seed.
  explicit DirectModel(const DirectModelParams<Scalar>& p = {})
      : p_((throw_if_invalid(p.validate()), p)), net_(p.training) {
    initial_ = net_;
    reset_weights();
  }

  /// Start from given weights (e.g. `backstep identify`'s); reset() returns to them.
  /// Not real-time safe. The weights are taken, the training options stay this model's.
  void set_initial_weights(const Net& net) {
    initial_ = net;
    initial_.set_train_options(p_.training);
    initial_.reset_momentum();
    net_ = initial_;
    trained_ = p_.warmup_periods;  // a pre-trained model needs no warm-up
    pretrained_ = true;
    pending_ = false;
  }

  /// Back to the initial weights. Real-time safe.
  void reset() noexcept {
    net_ = initial_;
    has_input_ = false;
    have_jacobian_ = false;
    pending_ = false;
    trained_ = pretrained_ ? p_.warmup_periods : 0;
    last_error_ = Scalar(0);
  }

  /// The input x̃ of the period that starts now. Real-time safe.
  void record_command(const Vec2<Scalar>& command, const PlantState<Scalar>& measured) noexcept {
    record_command(command, measured, HeadingRotation<Scalar>::of(measured[2]));
  }
  /// The same with cos θ, sin θ of the measured heading already known.
  void record_command(const Vec2<Scalar>& command, const PlantState<Scalar>& measured,
                      const HeadingRotation<Scalar>& heading) noexcept {
    input_ << command[0] / p_.speed_scale, command[1] / p_.turn_scale, measured[3] / p_.speed_scale,
        measured[4] / p_.turn_scale;
    start_pose_ = measured.template head<3>();
    start_heading_ = heading;
    has_input_ = true;
  }

  /// The period that started at the last record_command() ended with
  /// `measured`: predict, compute the Jacobian there, then learn the actual
  /// increment. Real-time safe; a fault leaves the weights unchanged.
  Status observe(const PlantState<Scalar>& measured, Scalar dt) noexcept {
    const Status s = evaluate(measured, dt);
    learn();
    return s;
  }

  /// observe()'s first half: predict and compute the Jacobian at the last
  /// period's input, and hold its target for learn(). The weights do not
  /// move, so a caller whose step then faults just does not call learn().
  /// Real-time safe.
  Status evaluate(const PlantState<Scalar>& measured, Scalar dt) noexcept {
    pending_ = false;
    if (!has_input_) return Status::ok;
    if (!valid_dt(dt)) return Status::fault_invalid_dt;
    target_ = tracking_error(Vec3<Scalar>(measured.template head<3>()), start_pose_, start_heading_)
                  .cwiseQuotient(output_scale(dt));  // normalised_increment(start_pose_, measured, dt)
    if (!all_finite(target_)) return Status::fault_invalid_input;
    Status s = net_.forward(input_);
    if (is_fault(s)) return s;
    last_error_ = (net_.output() - target_).norm();
    physical_error_ = (net_.output() - target_).cwiseProduct(output_scale(dt));
    s = net_.template jacobian_columns<0, 2>(jacobian_);
    have_jacobian_ = !is_fault(s);
    pending_ = p_.online;
    return Status::ok;
  }

  /// observe()'s second half: one backprop step towards the target held by
  /// the last evaluate() (at its activations: no forward() in between).
  /// Real-time safe.
  void learn() noexcept {
    if (!pending_) return;
    pending_ = false;
    Scalar rate = p_.training.learning_rate;
    if ((p_.dead_zone.array() > Scalar(0)).any()) {
      Scalar rho2 = Scalar(0);
      for (int i = 0; i < 3; ++i)
        if (p_.dead_zone[i] > Scalar(0)) rho2 += (physical_error_[i] / p_.dead_zone[i]) * (physical_error_[i] / p_.dead_zone[i]);
      if (!(rho2 > Scalar(1))) return;  // inside the dead zone: nothing to learn
      rate *= Scalar(1) - Scalar(1) / std::sqrt(rho2);
    }
    if (!is_fault(net_.train(target_, rate))) ++trained_;
  }

  /// G = T_e ∂Δq/∂[v_c, ω_c] in physical units; zero (no adaptation) during
  /// the warm-up. Real-time safe.
  Mat32<Scalar> sensitivity(Scalar dt) const noexcept {
    // A sample evaluated but not yet learnt counts: G is the same either way.
    if (!have_jacobian_ || trained_ + int(pending_) < p_.warmup_periods) return Mat32<Scalar>::Zero();
    const Vec3<Scalar> out_scale = output_scale(dt);
    const Vec2<Scalar> in_scale(Scalar(1) / p_.speed_scale, Scalar(1) / p_.turn_scale);
    return out_scale.asDiagonal() * jacobian_ * in_scale.asDiagonal();
  }

  /// Predicted Δq (physical units) for commands and measured velocity.
  /// Real-time safe (uses the network's activation buffers, so a sample
  /// evaluated and not yet learnt is dropped).
  Vec3<Scalar> predict(const Vec2<Scalar>& command, const Vec2<Scalar>& velocity, Scalar dt) noexcept {
    pending_ = false;
    typename Net::Input x;
    x << command[0] / p_.speed_scale, command[1] / p_.turn_scale, velocity[0] / p_.speed_scale,
        velocity[1] / p_.turn_scale;
    net_.forward(x);
    return output_scale(dt).cwiseProduct(net_.output());
  }

  /// ỹ, the normalised target for the motion from `from` to `to` over dt.
  typename Net::Output normalised_increment(const Vec3<Scalar>& from, const Vec3<Scalar>& to, Scalar dt) const noexcept {
    Vec3<Scalar> d = tracking_error(to, from);  // T_e(θ_from)(to − from), Δθ wrapped
    return d.cwiseQuotient(output_scale(dt));
  }

  /// The scales of the normalised increment over dt: [v_s dt, v_s ω_s dt²/2, ω_s dt].
  Vec3<Scalar> output_scale(Scalar dt) const noexcept {
    return Vec3<Scalar>(p_.speed_scale * dt, p_.speed_scale * p_.turn_scale * dt * dt / Scalar(2), p_.turn_scale * dt);
  }

  /// ‖ỹ − target‖ of the last observed period (normalised units).
  Scalar last_prediction_error() const noexcept { return last_error_; }
  /// That error as an increment [Δx, Δy, Δθ] [m, m, rad] (what the dead zone sees).
  const Vec3<Scalar>& last_increment_error() const noexcept { return physical_error_; }
  /// Periods trained online so far.
  int trained_periods() const noexcept { return trained_; }
  /// The network (for inspection, or to save its weights).
  const Net& net() const noexcept { return net_; }
  /// The network, writable (to load pre-trained weights).
  Net& net() noexcept { return net_; }
  /// The parameters it was built with.
  const DirectModelParams<Scalar>& params() const noexcept { return p_; }

 private:
  void reset_weights() {
    net_.initialize(p_.seed, p_.init_scale);
    initial_ = net_;
  }

  DirectModelParams<Scalar> p_;
  Net net_;
  Net initial_;
  typename Net::Input input_ = Net::Input::Zero();
  Vec3<Scalar> start_pose_ = Vec3<Scalar>::Zero();
  HeadingRotation<Scalar> start_heading_;
  Eigen::Matrix<Scalar, 3, 2> jacobian_ = Eigen::Matrix<Scalar, 3, 2>::Zero();
  typename Net::Output target_ = Net::Output::Zero();  ///< held by evaluate() for learn()
  Scalar last_error_ = Scalar(0);
  Vec3<Scalar> physical_error_ = Vec3<Scalar>::Zero();  ///< that error in m, m, rad (for the dead zone)
  int trained_ = 0;
  bool has_input_ = false, have_jacobian_ = false, pretrained_ = false, pending_ = false;
};

}  // namespace backstep
