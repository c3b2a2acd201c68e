// Floor 3: the simulated robot: reduced dynamics, friction, torque
// disturbance and model uncertainty, integrated by fixed-step RK4.
//
// Plant state s = [x, y, θ, v, ω]. The plant's parameters are its own: a
// controller holds a separate, nominal RobotParams (model uncertainty is the
// difference between the two).
//
// Between the commanded and the applied torque sit the motors (both off by
// default): a first-order lag (the current loop) and a DC motor's
// torque–speed limit (voltage saturation through back-EMF). On top of the
// motor torque act the disturbances: a bias and a sinusoid, Gaussian torque
// noise held over each control period, and a torque step (a push).
#pragma once

#include "backstep/dynamics.hpp"
#include "backstep/random.hpp"
#include "backstep/rk4.hpp"

namespace backstep {

/// Bounded additive torque disturbance on each wheel:
/// τ_d,i(t) = bias_i + amplitude_i sin(2π f t + phase_i).  |τ_d,i| ≤ |bias_i| + |amplitude_i|.
/// Plus, per wheel: Gaussian noise of standard deviation σ_n, a new sample
/// each control period held over it (period k's sample is a pure function
/// of (noise_seed, k): random.hpp), and a torque step τ_s over
/// [step_time, step_time + step_duration).
template <class Scalar>
struct TorqueDisturbance {
  Vec2<Scalar> bias = Vec2<Scalar>::Zero();       ///< [N m] right, left
  Vec2<Scalar> amplitude = Vec2<Scalar>::Zero();  ///< [N m]
  Scalar frequency = Scalar(0);                   ///< f [Hz]
  Vec2<Scalar> phase = Vec2<Scalar>::Zero();      ///< [rad]
  Vec2<Scalar> noise = Vec2<Scalar>::Zero();      ///< σ_n [N m], per wheel; 0 = none
  std::uint64_t noise_seed = 1;                   ///< seed of the noise
  Scalar step_time = Scalar(0);                   ///< [s] start of the torque step
  Scalar step_duration = Scalar(0);               ///< [s]; 0 = no step
  Vec2<Scalar> step_torque = Vec2<Scalar>::Zero();  ///< τ_s [N m], per wheel

  /// The first parameter out of range, named by its key, or no error.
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
    for (int i = 0; i < 2; ++i) {
      if (!(e = check_nonnegative(i == 0 ? "plant.disturbance.noise[0]" : "plant.disturbance.noise[1]", noise[i])).ok())
        return e;
      if (!(e = check_finite(i == 0 ? "plant.disturbance.step_torque[0]" : "plant.disturbance.step_torque[1]",
                             step_torque[i]))
               .ok())
        return e;
    }
    if (!(e = check_finite("plant.disturbance.step_time", step_time)).ok()) return e;
    if (!(e = check_nonnegative("plant.disturbance.step_duration", step_duration)).ok()) return e;
    return check_nonnegative("plant.disturbance.frequency", frequency);
  }

  /// False when the disturbance is identically zero.
  bool active() const noexcept {
    return (bias.array() != 0).any() || (amplitude.array() != 0).any() || noisy() || stepped();
  }
  /// True when the per-period noise is on.
  bool noisy() const noexcept { return (noise.array() != 0).any(); }
  /// True when a torque step is set.
  bool stepped() const noexcept { return step_duration > Scalar(0) && (step_torque.array() != 0).any(); }

  /// The noise held over control period k [N m]. Real-time safe.
  Vec2<Scalar> noise_at(std::uint64_t k) const noexcept {
    if (!noisy()) return Vec2<Scalar>::Zero();
    return noise.cwiseProduct(gaussian_pair<Scalar>(noise_seed, RandomStream::torque_noise, k));
  }
  /// The step's torque at time t [N m]. Real-time safe.
  Vec2<Scalar> step_at(Scalar t) const noexcept {
    return (stepped() && t >= step_time && t < step_time + step_duration) ? step_torque : Vec2<Scalar>::Zero();
  }

  /// Bias, sinusoid and step at time t (the noise is per period: noise_at).
  Vec2<Scalar> at(Scalar t) const noexcept {
    const Scalar wt = Scalar(2 * EIGEN_PI) * frequency * t;
    return Vec2<Scalar>(bias[0] + amplitude[0] * std::sin(wt + phase[0]),
                        bias[1] + amplitude[1] * std::sin(wt + phase[1])) +
           step_at(t);
  }

  /// τ_d at t, t + Δ, t + 2Δ, …: each wheel's phasor e^{i(2πf t + φ)}
  /// turned by 2πfΔ per advance(), so only the first sample calls libm.
  /// Drifts from at() by about an ulp per advance. Real-time safe.
  class Sequence {
   public:
    Sequence() noexcept = default;  ///< identically zero
    /// The disturbance d sampled from t every delta.
    Sequence(const TorqueDisturbance& d, Scalar t, Scalar delta) noexcept
        : bias_(d.bias), amplitude_(d.amplitude), d_(&d), t0_(t), delta_(delta) {
      const Scalar wt = Scalar(2 * EIGEN_PI) * d.frequency * t;
      for (int i = 0; i < 2; ++i) sin_cos(wt + d.phase[i], sin_[i], cos_[i]);
      sin_cos(Scalar(2 * EIGEN_PI) * d.frequency * delta, sin_step_, cos_step_);
    }
    /// τ_d at the current sample.
    Vec2<Scalar> value() const noexcept {
      const Vec2<Scalar> v = bias_ + amplitude_.cwiseProduct(sin_);
      return d_ && d_->stepped() ? Vec2<Scalar>(v + d_->step_at(t0_ + Scalar(j_) * delta_)) : v;
    }
    /// Move to the next sample, Δ later.
    void advance() noexcept {
      const Vec2<Scalar> s = sin_ * cos_step_ + cos_ * sin_step_;
      cos_ = cos_ * cos_step_ - sin_ * sin_step_;
      sin_ = s;
      ++j_;
    }

   private:
    Vec2<Scalar> bias_ = Vec2<Scalar>::Zero(), amplitude_ = Vec2<Scalar>::Zero(), sin_ = Vec2<Scalar>::Zero(),
                 cos_ = Vec2<Scalar>::Ones();
    const TorqueDisturbance* d_ = nullptr;  ///< for the step (the sequence lives within one plant step)
    Scalar t0_ = Scalar(0), delta_ = Scalar(0);
    Scalar sin_step_ = Scalar(0), cos_step_ = Scalar(1);
    long j_ = 0;  ///< samples advanced: the stage time is t0 + j Δ
  };
};

/// The motors between the commanded torque τ_c and the applied torque, per
/// wheel (both parts off by default):
///  - a first-order lag T_a τ̇_a + τ_a = τ_c (a current loop), solved exactly
///    over the period (τ_c is held);
///  - a DC motor's torque–speed limit: in the driving direction (τ φ̇ > 0)
///    |τ| ≤ τ_stall (1 − |φ̇|/φ̇₀), zero beyond φ̇₀ (the supply voltage
///    against the back-EMF), and |τ| ≤ τ_stall when braking.
/// The applied torque is the lagged torque limited at the wheel's speed.
template <class Scalar>
struct ActuatorParams {
  Scalar time_constant = Scalar(0);  ///< T_a [s]; 0 = the torque appears as commanded
  Scalar stall_torque = std::numeric_limits<Scalar>::infinity();   ///< τ_stall [N m]; inf = no limit
  Scalar no_load_speed = std::numeric_limits<Scalar>::infinity();  ///< φ̇₀ [rad/s]; inf = a plain ±τ_stall limit

  /// The first parameter out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_nonnegative("plant.actuator.time_constant", time_constant)).ok()) return e;
    if (!(stall_torque > Scalar(0)))
      return {"plant.actuator.stall_torque", double(stall_torque), "> 0 (or .inf for no limit)"};
    if (!(no_load_speed > Scalar(0)))
      return {"plant.actuator.no_load_speed", double(no_load_speed), "> 0 (or .inf for no speed dependence)"};
    return {};
  }

  /// True when the first-order lag is on.
  bool lagged() const noexcept { return time_constant > Scalar(0); }
  /// True when the torque–speed limit is on.
  bool limited() const noexcept { return stall_torque < std::numeric_limits<Scalar>::infinity(); }
  /// True when either part is on.
  bool active() const noexcept { return lagged() || limited(); }

  /// The torque a motor turning at `wheel_speed` delivers when asked for
  /// `torque`. Real-time safe.
  Scalar limit(Scalar torque, Scalar wheel_speed) const noexcept {
    if (!limited()) return torque;
    const bool driving = torque * wheel_speed > Scalar(0);
    const Scalar cap =
        driving ? stall_torque * std::max(Scalar(0), Scalar(1) - std::abs(wheel_speed) / no_load_speed) : stall_torque;
    return std::min(std::max(torque, -cap), cap);
  }
};

/// The motors' state: the lagged torque τ_a [N m] (before the speed limit).
template <class Scalar>
struct ActuatorState {
  /// τ_a, per wheel [N m]
  Vec2<Scalar> torque = Vec2<Scalar>::Zero();
};

/// What one period of the plant reports besides the new state.
template <class Scalar>
struct PlantStepInfo {
  Vec2<Scalar> wheel_angle_change = Vec2<Scalar>::Zero();  ///< [Δφ_R, Δφ_L] over the period [rad] (no slip)
  Vec2<Scalar> applied_torque = Vec2<Scalar>::Zero();      ///< the motor torque applied at the period's start [N m]
};

/// Everything that defines the simulated robot.
template <class Scalar>
struct PlantParams {
  /// the physical robot
  RobotParams<Scalar> robot;
  /// viscous friction on the wheels
  WheelFriction<Scalar> friction;
  /// the torque disturbance on the wheels
  TorqueDisturbance<Scalar> disturbance;
  /// the motors
  ActuatorParams<Scalar> actuator;

  /// The first invalid parameter of any part, or no error.
  ParamError validate() const noexcept {
    ParamError e = robot.validate();
    if (!e.ok()) return e;
    if (!(e = friction.validate()).ok()) return e;
    if (!(e = actuator.validate()).ok()) return e;
    return disturbance.validate();
  }
};

template <class Scalar>
using PlantState = Vec5<Scalar>;  ///< [x, y, θ, v, ω]

/// The simulated robot: the reduced dynamics with friction, disturbance and motors, integrated by RK4
/// over each control period (docs/theory.md 3.3).
template <class Scalar>
class Plant {
 public:
  /// Validates params (throws InvalidParameter).
  explicit Plant(const PlantParams<Scalar>& params = {})
      : params_((throw_if_invalid(params.validate()), params)),
        dynamics_(params.robot, params.friction),
        disturbed_(params.disturbance.active()),
        actuated_(params.actuator.active()) {}

  /// ṡ = [v cos θ, v sin θ, ω, v̇, ω̇] with the motor torque τ plus the
  /// disturbance's bias, sinusoid and step at time t (add a period's noise,
  /// TorqueDisturbance::noise_at, to τ). Real-time safe.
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

  /// The torque the motors apply at body velocity η when their lagged torque
  /// is τ_a (the torque–speed limit at each wheel's speed). Real-time safe.
  Vec2<Scalar> applied_torque(const Vec2<Scalar>& lagged, const Vec2<Scalar>& eta) const noexcept {
    if (!params_.actuator.limited()) return lagged;
    const Vec2<Scalar> wheel_speed = body_to_wheel(params_.robot.geometry(), eta);
    return Vec2<Scalar>(params_.actuator.limit(lagged[0], wheel_speed[0]),
                        params_.actuator.limit(lagged[1], wheel_speed[1]));
  }

  /// Advance `state` over [t, t + dt] with the motor torque held constant
  /// (zero-order hold), in `substeps` classical RK4 steps; θ is wrapped
  /// afterwards. Real-time safe. On a non-finite input or dt ≤ 0 the state
  /// is unchanged. The motors apply the torque as commanded; with a lag or
  /// torque–speed limit configured, the lag starts from the command (no
  /// memory): use the overload with an ActuatorState to carry it.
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
    ActuatorState<Scalar> actuator{motor_torque};
    return step(state, actuator, motor_torque, t, dt, substeps, nullptr);
  }

  /// The same with the motors' state carried from period to period (the
  /// lag's torque, updated to its value at t + dt) and, when `info` is given,
  /// the wheels' angle change and the applied torque at t reported.
  /// With no lag and no torque–speed limit `actuator` becomes the command.
  /// Period k = round(t / dt) draws the torque noise sample k. Real-time safe.
  Status step(PlantState<Scalar>& state, ActuatorState<Scalar>& actuator, const Vec2<Scalar>& command, Scalar t,
              Scalar dt, int substeps, PlantStepInfo<Scalar>* info = nullptr) const noexcept {
    if (!valid_dt(dt) || substeps < 1) return Status::fault_invalid_dt;
    if (!all_finite(state) || !all_finite(command) || !all_finite(actuator.torque) || !is_finite(t))
      return Status::fault_invalid_input;
    const Vec2<Scalar> noise =
        params_.disturbance.noisy() ? params_.disturbance.noise_at(period_index(t, dt)) : Vec2<Scalar>::Zero();
    PlantState<Scalar> x = state;
    Vec2<Scalar> travel = Vec2<Scalar>::Zero();  // [∫v dt, ∫ω dt] over the period
    Vec2<Scalar> lagged = command;
    if (actuated_) {
      if (info) info->applied_torque = applied_torque(actuator.torque, state.template tail<2>());
      integrate_actuated(x, travel, actuator.torque, command, noise, t, dt, substeps, &lagged);
    } else {
      if (info) info->applied_torque = command;
      if (info)
        integrate<true>(x, travel, Vec2<Scalar>(command + noise), t, dt, substeps);
      else
        integrate<false>(x, travel, Vec2<Scalar>(command + noise), t, dt, substeps);
    }
    if (!all_finite(x) || !all_finite(lagged)) return Status::fault_invalid_input;
    state = x;
    actuator.torque = lagged;
    if (info) {
      info->wheel_angle_change = body_to_wheel(params_.robot.geometry(), travel);  // [∫φ̇_R, ∫φ̇_L]
    }
    return Status::ok;
  }

  /// The parameters it was built with.
  const PlantParams<Scalar>& params() const noexcept { return params_; }
  /// The reduced dynamics it integrates.
  const ReducedDynamics<Scalar>& dynamics() const noexcept { return dynamics_; }

 private:
  static Vec2<Scalar> direction(const HeadingRotation<Scalar>& r) noexcept { return Vec2<Scalar>(r.c, r.s); }

  static std::uint64_t period_index(Scalar t, Scalar dt) noexcept {
    const Scalar k = std::round(t / dt);
    return k > Scalar(0) ? std::uint64_t(k) : 0;
  }

  /// One RK4 substep's pose from the start velocity η and the stage
  /// velocities (η itself advanced by the caller): the stage headings by
  /// rotation of the start heading (see step()).
  static void advance_pose(Vec2<Scalar>& position, Scalar& theta, HeadingRotation<Scalar>& heading, Scalar h,
                           const Vec2<Scalar>& eta, const Vec2<Scalar>& eta2, const Vec2<Scalar>& eta3,
                           const Vec2<Scalar>& eta4) noexcept {
    const Scalar half = h / Scalar(2), sixth = h / Scalar(6);
    const HeadingRotation<Scalar> h2 = heading.plus(half * eta[1]), h3 = heading.plus(half * eta2[1]),
                                  h4 = heading.plus(h * eta3[1]);
    const Scalar dtheta = sixth * (eta[1] + Scalar(2) * (eta2[1] + eta3[1]) + eta4[1]);
    position += sixth * (eta[0] * direction(heading) + Scalar(2) * (eta2[0] * direction(h2) + eta3[0] * direction(h3)) +
                         eta4[0] * direction(h4));
    theta += dtheta;
    heading = heading.plus(dtheta);
  }

  /// The motor torque applied as held (the ideal motors): M̄⁻¹ B̄ τ once,
  /// or once per stage time with a disturbance. `travel` accumulates ∫v, ∫ω
  /// when kTravel.
  template <bool kTravel>
  void integrate(PlantState<Scalar>& x, Vec2<Scalar>& travel, const Vec2<Scalar>& held_torque, Scalar t, Scalar dt,
                 int substeps) const noexcept {
    const Scalar h = dt / Scalar(substeps), half = h / Scalar(2), sixth = h / Scalar(6);
    // u = M̄⁻¹ B̄ (τ + τ_d) at the stage times t + j h/2; without a
    // disturbance one u serves the whole period.
    typename TorqueDisturbance<Scalar>::Sequence disturbance;
    if (disturbed_) disturbance = {params_.disturbance, t, half};
    const auto input = [&]() noexcept {
      return dynamics_.input_acceleration(Vec2<Scalar>(held_torque + disturbance.value()));
    };
    const auto next_input = [&]() noexcept {
      disturbance.advance();
      return input();
    };
    const Vec2<Scalar> held = input();
    Vec2<Scalar> u1 = held;  // a substep's end is the next one's start
    Vec2<Scalar> position = x.template head<2>(), eta = x.template tail<2>();
    Scalar theta = x[2];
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
      if (kTravel) travel += sixth * (eta + Scalar(2) * (eta2 + eta3) + eta4);
      advance_pose(position, theta, heading, h, eta, eta2, eta3, eta4);
      eta += sixth * (a1 + Scalar(2) * (a2 + a3) + a4);
      u1 = u4;
    }
    x << position[0], position[1], wrap_angle(theta), eta[0], eta[1];
  }

  /// With the motors' lag and torque–speed limit: the applied torque
  /// depends on the stage's time (the lag, exact for a held command:
  /// τ_a(s) = τ_c + (τ_a(t) − τ_c) e^{−(s−t)/T_a}) and on its wheel speeds
  /// (the limit), so each of the four stages of a substep evaluates it.
  /// `lagged` gets τ_a(t + dt).
  void integrate_actuated(PlantState<Scalar>& x, Vec2<Scalar>& travel, const Vec2<Scalar>& lagged_start,
                          const Vec2<Scalar>& command, const Vec2<Scalar>& noise, Scalar t, Scalar dt, int substeps,
                          Vec2<Scalar>* lagged) const noexcept {
    const ActuatorParams<Scalar>& act = params_.actuator;
    const Scalar h = dt / Scalar(substeps), half = h / Scalar(2), sixth = h / Scalar(6);
    const Scalar decay = act.lagged() ? std::exp(-half / act.time_constant) : Scalar(0);  // per half substep
    const Vec2<Scalar> gap0 = lagged_start - command;  // τ_a − τ_c at t
    Scalar fade = Scalar(1);                           // e^{−(s−t)/T_a} at the current stage time s
    long j = 0;                                        // stage times t + j h/2
    const auto acceleration = [&](const Vec2<Scalar>& eta, Scalar fade_now, long stage) noexcept {
      const Vec2<Scalar> tau_a = act.lagged() ? Vec2<Scalar>(command + fade_now * gap0) : command;
      Vec2<Scalar> tau = applied_torque(tau_a, eta) + noise;
      if (disturbed_) tau += params_.disturbance.at(t + Scalar(stage) * half);
      return dynamics_.acceleration(eta, tau);
    };
    Vec2<Scalar> position = x.template head<2>(), eta = x.template tail<2>();
    Scalar theta = x[2];
    HeadingRotation<Scalar> heading = HeadingRotation<Scalar>::of(theta);
    for (int i = 0; i < substeps; ++i) {
      const Scalar f_mid = fade * decay, f_end = f_mid * decay;
      const Vec2<Scalar> a1 = acceleration(eta, fade, j);
      const Vec2<Scalar> eta2 = eta + half * a1;
      const Vec2<Scalar> a2 = acceleration(eta2, f_mid, j + 1);
      const Vec2<Scalar> eta3 = eta + half * a2;
      const Vec2<Scalar> a3 = acceleration(eta3, f_mid, j + 1);
      const Vec2<Scalar> eta4 = eta + h * a3;
      const Vec2<Scalar> a4 = acceleration(eta4, f_end, j + 2);
      travel += sixth * (eta + Scalar(2) * (eta2 + eta3) + eta4);
      advance_pose(position, theta, heading, h, eta, eta2, eta3, eta4);
      eta += sixth * (a1 + Scalar(2) * (a2 + a3) + a4);
      fade = f_end;
      j += 2;
    }
    x << position[0], position[1], wrap_angle(theta), eta[0], eta[1];
    *lagged = act.lagged() ? Vec2<Scalar>(command + fade * gap0) : command;
  }

  PlantParams<Scalar> params_;
  ReducedDynamics<Scalar> dynamics_;
  bool disturbed_, actuated_;
};

}  // namespace backstep
