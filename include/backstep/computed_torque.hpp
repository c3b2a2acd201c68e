// Floor 4: computed-torque back-stepping (docs/theory.md section 10,
// after Fierro & Lewis, J. Intell. Robot. Syst. 1997 and IEEE
// Trans. Neural Netw. 9(4), 1998), model-based and neural.
//
// Both controllers run Kanayama's kinematic law (KanayamaController, with
// its speed and acceleration limits) for v_c = [v_c, ω_c] and its rate
// v̇_c (the limited command's change over the period), and close a torque
// loop on the body-velocity error e_c = v_c − η, η = [v, ω] measured.
// The robot obeys M̄ η̇ + ω N η + F̄ η = B̄ τ (+ disturbance), dynamics.hpp.
//
// "computed-torque": the nominal model inverted,
//     τ = B̄⁻¹ [ M̄ (v̇_c + K₄ e_c) + ω N η + F̄ η ],   K₄ = diag(k4_v, k4_ω) [1/s]
// so that on the exact model ė_c = −K₄ e_c. M̄, N, B̄, F̄ come from a
// ReducedDynamics of the controller's own RobotParams and nominal friction
// (computed once at construction).
//
// "nn-computed-torque": no masses or inertias; the only model knowledge is
// the kinematics R, L (the input map B̄ = Tᵀ, T the inverse kinematics
// φ̇ = T η). Everything is written in wheel space: e_w = T e_c [rad/s] and
//     τ = f̂ + K_w e_w − γ,     f̂ = Ŵᵀ σ(V̂ᵀ x̄)  [N m, per wheel]
//     γ = −K_z (‖Ẑ‖_F + Z_M) e_w,   Ẑ = diag(Ŵ, V̂)
// This is Fierro & Lewis' B̄τ = f̂ + K₄ e_c − γ after the change of
// coordinates by the known T (multiply by B̄⁻¹ = T⁻ᵀ): their Lyapunov proof
// holds unchanged with M_w = T⁻ᵀ M̄ T⁻¹ and r = e_w. Wheel space puts both
// outputs in N m and both errors in rad/s, so one learning rate suits both,
// and K_w has the units of the PD loop's K_P. The network learns
// f_w = B̄⁻¹ (M̄ v̇_c + ω N v_c + F̄ η) plus whatever bounded torque the plant
// adds (disturbance bias, model error).
//
// Input x̄ = [1, v/v_s, ω/ω_s, v_c/v_s, ω_c/ω_s, v̇_c/a_s, ω̇_c/α_s] (bias first).
//
// Weight tuning (Lewis, Yeşildirek & Liu, IEEE TNN 7(2) 1996, Thm 3.2, the
// "augmented backprop" law Fierro & Lewis use), continuous time, with
// σ̂ = [1; σ(V̂ᵀx̄)] ∈ R^{H+1}, σ̂' = ∂σ̂/∂(V̂ᵀx̄) = [0; diag(σ(1−σ))] ∈ R^{(H+1)×H}:
//     Ŵ̇ = F σ̂ e_wᵀ − F σ̂' V̂ᵀ x̄ e_wᵀ − κ F ‖e_w‖ Ŵ
//     V̂̇ = G x̄ (σ̂'ᵀ Ŵ e_w)ᵀ − κ G ‖e_w‖ V̂
// with F = f I, G = g I. Lewis' Ŵ is (H+1)×2 and V̂ is (In+1)×H; they are
// stored transposed, in SigmoidNet's layout (W = Ŵᵀ: 2×(H+1), V = V̂ᵀ:
// H×(In+1), column 0 the biases). Integrated by forward Euler over the
// step's dt (both derivatives at the weights that produced this period's
// torque), then projected radially onto ‖W‖_F ≤ w_max, ‖V‖_F ≤ v_max (a
// safety net; the κ term alone bounds the weights in continuous time).
// While a wheel torque saturates the law is frozen (anti-windup: the error
// then measures the actuator limit, not the network's error).
// W starts at zero (the K_w term carries the start), V at small uniform
// random values from a fixed seed (SigmoidNet::initialize).
//
// Real-time: `step` is noexcept and allocation-free, returns a Status; on a
// NaN/Inf input or dt ≤ 0 it outputs zero torque and leaves the rate
// limiter and the weights unchanged. Construction validates and throws.
#pragma once

#include <cstdint>

#include "backstep/controller.hpp"
#include "backstep/sigmoid_net.hpp"

namespace backstep {

// ---------------------------------------------------------------------------
// Model-based computed torque

/// The torque loop of "computed-torque" (config: controller.computed_torque.*).
template <class Scalar>
struct ComputedTorqueLoop {
  /// K₄ = diag(k4_v, k4_ω) [1/s]: the velocity error's decay rates on the
  /// exact model. Default 30 1/s: about 8× the outer Kanayama loop (√(K_y) v_r
  /// ≈ 3.7 rad/s, K_θ v_r ≈ 7.5 1/s at the paper's gains and 0.5 m/s) and
  /// well inside the 100 Hz loop (K₄ T = 0.3 < 1: no overshoot per period).
  Vec2<Scalar> k4 = Vec2<Scalar>::Constant(Scalar(30));
  /// Viscous wheel friction b_w the model assumes [N m s/rad]; 0 = none modelled.
  Scalar model_viscous_friction = Scalar(0);

  /// The first gain out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.computed_torque.k4_v", k4[0])).ok()) return e;
    if (!(e = check_positive("controller.computed_torque.k4_omega", k4[1])).ok()) return e;
    return check_nonnegative("controller.computed_torque.model_viscous_friction", model_viscous_friction);
  }

  /// The same loop in another scalar type.
  template <class To>
  ComputedTorqueLoop<To> cast() const {
    return {k4.template cast<To>(), To(model_viscous_friction)};
  }
};

/// Everything "computed-torque" is configured with.
template <class Scalar>
struct ComputedTorqueParams {
  /// Kanayama's gains
  KanayamaGains<Scalar> gains;
  /// speed and acceleration limits of the command
  VelocityLimits<Scalar> limits;
  RobotParams<Scalar> model;  ///< the nominal robot the torque is computed for
  /// the torque loop
  ComputedTorqueLoop<Scalar> loop;
  Scalar torque_max = Scalar(10);  ///< per-wheel |τ| [N m] (the PD loop's limit)
  bool curvature_keeping = true;   ///< scale both torques together when one saturates
  PhysicalLimits<Scalar> physical;  ///< clip to the traction and tipping limits
  PostureGains<Scalar> posture;     ///< the law while the reference is at rest

  /// Gains, limits, torque limit, curvature keeping, physical limits and posture law of the PD baseline.
  static ComputedTorqueParams from(const BacksteppingParams<Scalar>& b, const RobotParams<Scalar>& model,
                                   const ComputedTorqueLoop<Scalar>& loop) {
    return {b.gains, b.limits, model, loop, b.wheel_pd.torque_max, b.wheel_pd.curvature_keeping, b.physical, b.posture};
  }

  /// The first invalid parameter of any part, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = gains.validate()).ok()) return e;
    if (!(e = limits.validate()).ok()) return e;
    if (!(e = posture.validate()).ok()) return e;
    if (!(e = model.validate()).ok()) return e;
    if (!(e = loop.validate()).ok()) return e;
    if (!(e = physical.validate()).ok()) return e;
    return check_positive("controller.wheel_pd.torque_max", torque_max);
  }
};

namespace detail {
/// The kinematic half both computed-torque controllers share: the checks of
/// the measured state and dt, then Kanayama's law with its rate limiter.
template <class Scalar>
Status kinematic_step(KanayamaController<Scalar>& kinematic, PhysicalLimiter<Scalar>& physical,
                      const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured,
                      const KanayamaGains<Scalar>& gains, Scalar dt, KanayamaOutput<Scalar>& out) noexcept {
  if (!valid_dt(dt)) return Status::fault_invalid_dt;
  if (!all_finite(measured)) return Status::fault_invalid_input;
  if (physical.enabled()) {
    const Vec2<Scalar> a = physical.acceleration_range(measured[4]);
    kinematic.set_acceleration_range(a[0], a[1]);
  }
  return kinematic.step(ref, Vec3<Scalar>(measured.template head<3>()), gains, dt, out);
}
}  // namespace detail

/// Kanayama + the nominal model's inverse dynamics ("computed-torque").
template <class Scalar>
class ComputedTorqueController final : public Controller<Scalar> {
 public:
  /// Validates (throws InvalidParameter) and evaluates M̄, N, B̄⁻¹, F̄ once.
  explicit ComputedTorqueController(const ComputedTorqueParams<Scalar>& p = {})
      : p_((throw_if_invalid(p.validate()), p)), kinematic_(p.limits, p.posture), physical_(p.physical) {
    WheelFriction<Scalar> friction;
    friction.viscous = p.loop.model_viscous_friction;
    const ReducedDynamics<Scalar> model(p.model, friction);
    M_ = model.mass_matrix();
    N_ = model.coriolis_factor();
    F_ = model.friction_matrix();
    B_inv_ = model.input_matrix().inverse();
  }

  /// One period. Real-time safe.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    const Vec2<Scalar> last_command = kinematic_.last_command();
    Status s = detail::kinematic_step(kinematic_, physical_, ref, measured, p_.gains, dt, kin_);
    if (is_fault(s)) return fault_output(out, s);
    const Vec2<Scalar> eta = measured.template tail<2>();
    const Vec2<Scalar> e_c = kin_.command - eta;
    const Vec2<Scalar> accel = kin_.command_rate + p_.loop.k4.cwiseProduct(e_c);
    const Vec2<Scalar> tau = B_inv_ * (M_ * accel + (eta[1] * N_ + F_) * eta);
    if (!all_finite(tau)) {  // finite but huge speeds overflow ω N η
      kinematic_.reset(last_command);
      return fault_output(out, Status::fault_invalid_input);
    }
    unsaturated_ = tau;
    bool saturated = false;
    out.torque = physical_.clip(saturate_torque(unsaturated_, p_.torque_max, p_.curvature_keeping, &saturated), s);
    out.command = kin_.command;
    out.error = kin_.error;
    out.gains = p_.gains.vector();
    out.velocity_error = e_c;
    return saturated ? s | Status::torque_saturated : s;
  }

  void reset(const PlantState<Scalar>& measured) noexcept override {
    kinematic_.reset(measured.template tail<2>());
    unsaturated_.setZero();
  }
  const char* name() const noexcept override { return "computed-torque"; }

  /// The parameters it was built with.
  const ComputedTorqueParams<Scalar>& params() const noexcept { return p_; }
  /// The kinematic law's output of the last step (error, command).
  const KanayamaOutput<Scalar>& kinematic_output() const noexcept { return kin_; }
  /// τ of the last successful step before saturation [N m].
  const Vec2<Scalar>& unsaturated_torque() const noexcept { return unsaturated_; }

 private:
  ComputedTorqueParams<Scalar> p_;
  KanayamaController<Scalar> kinematic_;
  PhysicalLimiter<Scalar> physical_;
  KanayamaOutput<Scalar> kin_;
  Mat2<Scalar> M_, N_, F_, B_inv_;
  Vec2<Scalar> unsaturated_ = Vec2<Scalar>::Zero();
};

// ---------------------------------------------------------------------------
// The two-layer network with Lewis' weight tuning

/// Learning rates and bounds of the tuning law (see the file comment).
///
/// Why f = 10: for moderate V̂ᵀx̄ each hidden unit's σ − σ'·V̂ᵀx̄ is close
/// to ½, so the Ŵ law acts first as an integral action of gain
/// ≈ f (1 + H/4) ≈ 35 N m/rad on e_w (H = 10); with K_w = 5 N m s/rad its
/// zero is at ≈ 7 1/s, well below the wheel loop's ≈ 70 1/s. Measured on
/// circular_mismatch: 0.1× to 20× of (f, g) all track; from ≈ 30× f the
/// Euler step of the law at T = 0.01 s starts to ring. g moves V̂ through
/// Ŵ, which stays small here, so it matters little (measured 0–100).
template <class Scalar>
struct FierroLewisTuning {
  Scalar f = Scalar(10);      ///< F = f I, output layer [N m/rad] (Ŵ in N m, e_w in rad/s)
  Scalar g = Scalar(1);       ///< G = g I, hidden layer [1/(N m rad)] (V̂ dimensionless)
  Scalar kappa = Scalar(0.1); ///< κ, e-modification [s/rad] (multiplies ‖e_w‖)
  Scalar w_max = Scalar(50);  ///< projection bound ‖Ŵ‖_F [N m] (a run reaches ≈ 3)
  Scalar v_max = Scalar(20);  ///< projection bound ‖V̂‖_F [-] (starts ≈ 1.9)

  /// The first parameter out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_nonnegative("controller.nn_computed_torque.learning_rate_w", f)).ok()) return e;
    if (!(e = check_nonnegative("controller.nn_computed_torque.learning_rate_v", g)).ok()) return e;
    if (!(e = check_nonnegative("controller.nn_computed_torque.kappa", kappa)).ok()) return e;
    if (!(e = check_positive("controller.nn_computed_torque.w_max", w_max)).ok()) return e;
    return check_positive("controller.nn_computed_torque.v_max", v_max);
  }
};

/// f̂ = Ŵᵀ σ(V̂ᵀ x̄) with the weights stored as SigmoidNet's (V: H×(In+1),
/// W: Out×(H+1), column 0 the biases, linear output) and tuned in place by
/// the law of the file comment. `forward` and `tune` are real-time safe.
template <class Scalar, int In, int Hidden, int Out>
class FierroLewisNet {
 public:
  /// The network whose layout the weights share.
  using Net = SigmoidNet<Scalar, In, Hidden, Out, OutputKind::linear>;
  /// x, the network's input.
  using Input = typename Net::Input;
  /// f̂, the network's output.
  using Output = typename Net::Output;
  /// A vector of one value per hidden unit.
  using HiddenVector = typename Net::HiddenVector;
  /// V̂, hidden-layer weights (column 0 the biases).
  using WeightsV = typename Net::WeightsV;
  /// Ŵ, output-layer weights (column 0 the biases).
  using WeightsW = typename Net::WeightsW;
  /// x̄ = [1, x], the input with its bias entry.
  using InputBar = Eigen::Matrix<Scalar, In + 1, 1>;
  /// [1, σ], the hidden activations with their bias entry.
  using HiddenBar = Eigen::Matrix<Scalar, Hidden + 1, 1>;

  /// W = 0, V uniform in ±init_scale from `seed` (SigmoidNet::initialize;
  /// init_scale 0 = 1/√In). Not real-time safe.
  explicit FierroLewisNet(std::uint64_t seed = 1, Scalar init_scale = Scalar(0)) {
    Net net;
    net.initialize(seed, init_scale);
    V_ = net.V();
    W_.setZero();
  }

  /// Replace the weights (finite; throws InvalidParameter). Not real-time safe.
  void set_weights(const WeightsV& V, const WeightsW& W) {
    Net check;
    check.set_weights(V, W);  // validates
    V_ = V;
    W_ = W;
    valid_ = false;
  }

  /// b = V x̄, z = σ(b), y = W z̄ (SigmoidNet's forward pass, detail::hidden_forward);
  /// activations kept for `tune`. Real-time safe.
  Status forward(const Input& x) noexcept {
    valid_ = false;
    y_.setZero();
    if (!all_finite(x)) return Status::fault_invalid_input;
    Output y;
    detail::hidden_forward<Scalar, In, Hidden, Out>(V_, W_, x, xbar_, b_, zbar_, dsig_, y);
    if (!all_finite(y)) return Status::fault_invalid_input;
    y_ = y;
    valid_ = true;
    return Status::ok;
  }

  /// The tuning law's time derivatives [Ŵ̇ᵀ, V̂̇ᵀ in this layout] at the
  /// activations of the last forward, for error e (requires has_forward()).
  /// Real-time safe.
  void derivatives(const Output& e, const FierroLewisTuning<Scalar>& t, WeightsV& dV, WeightsW& dW) const noexcept {
    const Scalar en = e.norm();
    // σ̂' V̂ᵀ x̄ = [0; σ'(b) ⊙ b]
    HiddenBar corr;
    corr(0) = Scalar(0);
    corr.template tail<Hidden>() = dsig_.cwiseProduct(b_);
    // Ŵ̇ᵀ = f (e σ̂ᵀ − e (σ̂'V̂ᵀx̄)ᵀ − κ ‖e‖ Ŵᵀ)
    dW.noalias() = t.f * e.lazyProduct((zbar_ - corr).transpose());
    dW -= (t.f * t.kappa * en) * W_;
    // V̂̇ᵀ = g ((σ̂'ᵀ Ŵ e) x̄ᵀ − κ ‖e‖ V̂ᵀ),   σ̂'ᵀ Ŵ e = σ'(b) ⊙ (W[:,1:]ᵀ e)
    const HiddenVector back = dsig_.cwiseProduct(W_.template rightCols<Hidden>().transpose().lazyProduct(e));
    dV.noalias() = t.g * back.lazyProduct(xbar_.transpose());
    dV -= (t.g * t.kappa * en) * V_;
  }

  /// One forward-Euler step of the law over dt, then the projection.
  /// Returns fault_invalid_input and leaves the weights unchanged if there
  /// is no valid forward or e, dt or the result is not finite. Real-time safe.
  Status tune(const Output& e, Scalar dt, const FierroLewisTuning<Scalar>& t) noexcept {
    projected_ = false;
    if (!valid_ || !all_finite(e) || !valid_dt(dt)) return Status::fault_invalid_input;
    WeightsV dV;
    WeightsW dW;
    derivatives(e, t, dV, dW);
    WeightsV V = V_ + dt * dV;
    WeightsW W = W_ + dt * dW;
    if (!all_finite(V) || !all_finite(W)) return Status::fault_invalid_input;
    const Scalar nw = W.norm(), nv = V.norm();
    if (nw > t.w_max) {
      W *= t.w_max / nw;
      projected_ = true;
    }
    if (nv > t.v_max) {
      V *= t.v_max / nv;
      projected_ = true;
    }
    V_ = V;
    W_ = W;
    valid_ = false;  // the activations belong to the old weights
    return Status::ok;
  }

  /// ‖Ẑ‖_F = √(‖Ŵ‖²_F + ‖V̂‖²_F). Real-time safe.
  Scalar weight_norm() const noexcept { return std::sqrt(W_.squaredNorm() + V_.squaredNorm()); }

  /// V̂, the hidden-layer weights.
  const WeightsV& V() const noexcept { return V_; }
  /// Ŵ, the output-layer weights.
  const WeightsW& W() const noexcept { return W_; }
  /// f̂ of the last forward().
  const Output& output() const noexcept { return y_; }
  /// x̄ of the last forward().
  const InputBar& input_bar() const noexcept { return xbar_; }
  /// [1, σ] of the last forward().
  const HiddenBar& hidden_bar() const noexcept { return zbar_; }
  /// V̂ᵀ x̄ of the last forward().
  const HiddenVector& pre_activation() const noexcept { return b_; }
  /// σ' of the last forward().
  const HiddenVector& hidden_derivative() const noexcept { return dsig_; }
  /// True when the activations above belong to the current weights (a forward() since the last tune or
  /// reset).
  bool has_forward() const noexcept { return valid_; }
  /// True if the last successful tune hit a projection bound.
  bool last_tune_projected() const noexcept { return projected_; }

  /// The same network as a SigmoidNet (for its text format). Not real-time safe.
  Net to_sigmoid_net() const {
    Net net;
    net.set_weights(V_, W_);
    return net;
  }

 private:
  WeightsV V_;
  WeightsW W_;
  InputBar xbar_ = InputBar::Zero();
  HiddenVector b_ = HiddenVector::Zero();
  HiddenBar zbar_ = HiddenBar::Zero();
  HiddenVector dsig_ = HiddenVector::Zero();
  Output y_ = Output::Zero();
  bool valid_ = false;
  bool projected_ = false;
};

// ---------------------------------------------------------------------------
// Neural computed torque

/// The torque loop of "nn-computed-torque" (config: controller.nn_computed_torque.*).
template <class Scalar>
struct NnComputedTorqueLoop {
  /// K_w = diag(k_R, k_L) [N m s/rad] on the wheel-speed error e_w = T e_c.
  /// Default 5, the PD loop's K_P: the network adds learned feed-forward to
  /// the same proportional stiffness (the 100 Hz loop is near dead-beat for
  /// the turning mode at 5, K_w T / M_w,min ≈ 0.95, so do not go far above).
  Vec2<Scalar> k4 = Vec2<Scalar>::Constant(Scalar(5));
  /// F, G, κ and the projection bounds of the tuning law
  FierroLewisTuning<Scalar> tuning;
  /// K_z [N m s/rad] and Z_M [-] of the robust term γ = −K_z (‖Ẑ‖_F + Z_M) e_w:
  /// extra damping K_z (‖Ẑ‖_F + Z_M) ≤ 0.02 · (54 + 10) ≈ 1.3 N m s/rad at the bounds.
  Scalar k_z = Scalar(0.02);
  /// Z_M, the bound on ‖Z‖_F the robust term assumes [-]
  Scalar z_m = Scalar(10);
  // Input normalisation (inputs beyond ±1 only push the sigmoids further).
  Scalar speed_scale = Scalar(1.5);  ///< v_s [m/s]   (the default |v_c| limit)
  Scalar turn_scale = Scalar(4);     ///< ω_s [rad/s] (the default |ω_c| limit)
  Scalar accel_scale = Scalar(2.5);  ///< a_s [m/s²]  (half the default |v̇_c| limit)
  Scalar alpha_scale = Scalar(10);   ///< α_s [rad/s²]
  std::uint64_t seed = 1;            ///< V's initialisation
  Scalar init_scale = Scalar(0);     ///< V uniform ±init_scale; 0 = 1/√6 (Xavier-like)
  /// Tune also while a torque saturates. Off (anti-windup) by default: the
  /// tuning law's guarantee assumes the torque is applied as computed.
  /// (Measured on circular_mismatch: on, IAE 1.60 instead of 1.61 m s.)
  bool learn_when_saturated = false;

  /// The first parameter out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.nn_computed_torque.k4[0]", k4[0])).ok()) return e;
    if (!(e = check_positive("controller.nn_computed_torque.k4[1]", k4[1])).ok()) return e;
    if (!(e = tuning.validate()).ok()) return e;
    if (!(e = check_nonnegative("controller.nn_computed_torque.k_z", k_z)).ok()) return e;
    if (!(e = check_nonnegative("controller.nn_computed_torque.z_m", z_m)).ok()) return e;
    if (!(e = check_positive("controller.nn_computed_torque.speed_scale", speed_scale)).ok()) return e;
    if (!(e = check_positive("controller.nn_computed_torque.turn_scale", turn_scale)).ok()) return e;
    if (!(e = check_positive("controller.nn_computed_torque.accel_scale", accel_scale)).ok()) return e;
    if (!(e = check_positive("controller.nn_computed_torque.alpha_scale", alpha_scale)).ok()) return e;
    return check_nonnegative("controller.nn_computed_torque.init_scale", init_scale);
  }

  /// The same loop in another scalar type.
  template <class To>
  NnComputedTorqueLoop<To> cast() const {
    NnComputedTorqueLoop<To> c;
    c.k4 = k4.template cast<To>();
    c.tuning = {To(tuning.f), To(tuning.g), To(tuning.kappa), To(tuning.w_max), To(tuning.v_max)};
    c.k_z = To(k_z);
    c.z_m = To(z_m);
    c.speed_scale = To(speed_scale);
    c.turn_scale = To(turn_scale);
    c.accel_scale = To(accel_scale);
    c.alpha_scale = To(alpha_scale);
    c.seed = seed;
    c.init_scale = To(init_scale);
    c.learn_when_saturated = learn_when_saturated;
    return c;
  }
};

/// Everything "nn-computed-torque" is configured with.
template <class Scalar>
struct NnComputedTorqueParams {
  /// Kanayama's gains
  KanayamaGains<Scalar> gains;
  /// speed and acceleration limits of the command
  VelocityLimits<Scalar> limits;
  WheelGeometry<Scalar> geometry;  ///< R, L: the only model knowledge
  /// the network's torque loop
  NnComputedTorqueLoop<Scalar> loop;
  Scalar torque_max = Scalar(10);  ///< per-wheel |τ| [N m] (the PD loop's limit)
  /// scale both torques together when one saturates
  bool curvature_keeping = true;
  PhysicalLimits<Scalar> physical;  ///< clip to the traction and tipping limits (needs the robot's masses)
  PostureGains<Scalar> posture;     ///< the law while the reference is at rest

  /// Gains, limits, geometry, torque limit, curvature keeping, physical limits and posture law of the PD baseline.
  static NnComputedTorqueParams from(const BacksteppingParams<Scalar>& b, const NnComputedTorqueLoop<Scalar>& loop) {
    return {b.gains, b.limits, b.geometry, loop, b.wheel_pd.torque_max, b.wheel_pd.curvature_keeping, b.physical,
            b.posture};
  }

  /// The first invalid parameter of any part, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = gains.validate()).ok()) return e;
    if (!(e = limits.validate()).ok()) return e;
    if (!(e = posture.validate()).ok()) return e;
    if (!(e = geometry.validate()).ok()) return e;
    if (!(e = loop.validate()).ok()) return e;
    if (!(e = physical.validate()).ok()) return e;
    return check_positive("controller.wheel_pd.torque_max", torque_max);
  }
};

/// Kanayama + a network learning the inverse dynamics online ("nn-computed-torque").
template <class Scalar, int Hidden = 10>
class NnComputedTorqueController final : public Controller<Scalar> {
 public:
  /// Network inputs: [v/v_s, ω/ω_s, v_c/v_s, ω_c/ω_s, v̇_c/a_s, ω̇_c/α_s].
  static constexpr int kInputs = 6;
  /// The network learning the inverse dynamics.
  using Net = FierroLewisNet<Scalar, kInputs, Hidden, 2>;

  /// Validates p (throws InvalidParameter) and draws V̂ from p.loop.seed; Ŵ starts at zero.
  explicit NnComputedTorqueController(const NnComputedTorqueParams<Scalar>& p = {})
      : p_((throw_if_invalid(p.validate()), p)),
        kinematic_(p.limits, p.posture),
        physical_(p.physical),
        net_(p.loop.seed, p.loop.init_scale),
        initial_(net_) {}

  /// One period. Real-time safe.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    const Vec2<Scalar> last_command = kinematic_.last_command();
    Status s = detail::kinematic_step(kinematic_, physical_, ref, measured, p_.gains, dt, kin_);
    if (is_fault(s)) return fault_output(out, s);
    const Vec2<Scalar> eta = measured.template tail<2>();
    const NnComputedTorqueLoop<Scalar>& c = p_.loop;
    typename Net::Input x;
    x << eta[0] / c.speed_scale, eta[1] / c.turn_scale, kin_.command[0] / c.speed_scale,
        kin_.command[1] / c.turn_scale, kin_.command_rate[0] / c.accel_scale, kin_.command_rate[1] / c.alpha_scale;
    const Vec2<Scalar> e_w = body_to_wheel(p_.geometry, Vec2<Scalar>(kin_.command - eta));
    const Scalar robust_gain = c.k_z * (net_.weight_norm() + c.z_m);
    // The network sees finite inputs but huge ones overflow its pre-activations,
    // and huge speeds the feedback terms: a fault, and no state moves.
    const bool net_ok = !is_fault(net_.forward(x));
    const Vec2<Scalar> tau = net_.output() + c.k4.cwiseProduct(e_w) + robust_gain * e_w;  // − γ = + K_z(‖Ẑ‖+Z_M) e_w
    if (!net_ok || !all_finite(tau)) {
      kinematic_.reset(last_command);
      return fault_output(out, Status::fault_invalid_input);
    }
    e_w_ = e_w;
    robust_gain_ = robust_gain;
    unsaturated_ = tau;
    bool saturated = false;
    Status clip = Status::ok;
    out.torque = physical_.clip(saturate_torque(unsaturated_, p_.torque_max, p_.curvature_keeping, &saturated), clip);
    s |= clip;
    out.command = kin_.command;
    out.error = kin_.error;
    out.gains = p_.gains.vector();
    out.velocity_error = kin_.command - eta;
    tuned_ = false;
    // Anti-windup: a clipped torque (either limit) is not the network's error.
    const bool clipped = saturated || has(clip, Status::traction_limited);
    if (!clipped || c.learn_when_saturated) tuned_ = !is_fault(net_.tune(e_w_, dt, c.tuning));
    return saturated ? s | Status::torque_saturated : s;
  }

  /// Rate limiter from `measured`, weights back to their initial values.
  void reset(const PlantState<Scalar>& measured) noexcept override {
    kinematic_.reset(measured.template tail<2>());
    net_ = initial_;
    e_w_.setZero();
    unsaturated_.setZero();
    robust_gain_ = Scalar(0);
    tuned_ = false;
  }
  const char* name() const noexcept override { return "nn-computed-torque"; }

  /// The parameters it was built with.
  const NnComputedTorqueParams<Scalar>& params() const noexcept { return p_; }
  /// The kinematic law's output of the last step (error, command).
  const KanayamaOutput<Scalar>& kinematic_output() const noexcept { return kin_; }
  /// The network and its weights.
  const Net& net() const noexcept { return net_; }
  /// Replace the current and the reset weights (e.g. a saved run's). Not real-time safe.
  void set_weights(const typename Net::WeightsV& V, const typename Net::WeightsW& W) {
    net_.set_weights(V, W);
    initial_ = net_;
  }
  /// e_w = T e_c of the last step [rad/s].
  const Vec2<Scalar>& wheel_velocity_error() const noexcept { return e_w_; }
  /// τ of the last successful step before saturation [N m].
  const Vec2<Scalar>& unsaturated_torque() const noexcept { return unsaturated_; }
  /// K_z (‖Ẑ‖_F + Z_M) of the last step [N m s/rad].
  Scalar robust_gain() const noexcept { return robust_gain_; }
  /// Whether the last step moved the weights.
  bool last_step_tuned() const noexcept { return tuned_; }

 private:
  NnComputedTorqueParams<Scalar> p_;
  KanayamaController<Scalar> kinematic_;
  PhysicalLimiter<Scalar> physical_;
  KanayamaOutput<Scalar> kin_;
  Net net_;
  Net initial_;
  Vec2<Scalar> e_w_ = Vec2<Scalar>::Zero();
  Vec2<Scalar> unsaturated_ = Vec2<Scalar>::Zero();
  Scalar robust_gain_ = Scalar(0);
  bool tuned_ = false;
};

}  // namespace backstep
