// Floor 2: a two-layer sigmoid network with compile-time sizes (paper eqs.
// 42–47; docs/theory.md section 9).
//
//     x̄ = [1, x],  b = V x̄,  z = σ(b),  z̄ = [1, z],  a = W z̄,  y = σ_out(a)
//     σ(s) = 1 / (1 + e^(−s)),   σ' = σ (1 − σ)
//     linear output:          y = a,                      σ_out' = 1
//     scaled_sigmoid output:  y = lo + (hi − lo) σ(a),    σ_out' = (hi − lo) σ(a)(1 − σ(a))
//     ∂y/∂x = diag(σ_out'(a)) · W[:, 1:] · diag(σ'(b)) · V[:, 1:]
//
// `V` is Hidden × (In+1) and `W` is Out × (Hidden+1); column 0 of each holds
// the biases. All storage is fixed-size Eigen and every activation of the last
// `forward` is a member, so `forward`, `jacobian`, `loss_gradient` and `train`
// never allocate and are noexcept (real-time safe). Configuration (constructor
// and option setters) validates and throws `InvalidParameter`.
//
// Training minimises, at the activations of the last `forward`,
//
//     L = ½ Σ_o ω_o (y_o − t_o)²  +  ½ λ (‖V[:, 1:]‖² + ‖W[:, 1:]‖²)
//
// with per-output weights ω (`set_output_weights`, default 1) and weight
// decay λ applied to the weights only, never to the bias columns. One step:
// g = ∇L (data term + decay), optionally rescaled so that ‖g‖ ≤ clip over
// all of V and W together, then u = β u − η g, V += u_V, W += u_W
// (heavy-ball momentum β ∈ [0, 1); β = 0 is plain SGD).
// `loss_gradient` returns the gradient of the data term only.
//
// The weights' text format (`backstep identify`'s files) is in
// sigmoid_net_text.hpp.
#pragma once

#include "backstep/random.hpp"
#include "backstep/types.hpp"
#include "backstep/vector_exp.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace backstep {

/// The output layer: linear, or a sigmoid scaled to [lo, hi] per output.
enum class OutputKind { linear, scaled_sigmoid };

/// Name used in the text format: "linear" or "scaled_sigmoid".
constexpr const char* output_kind_name(OutputKind k) noexcept {
  return k == OutputKind::linear ? "linear" : "scaled_sigmoid";
}

/// SGD settings. `validate()` reports the first invalid field.
template <class Scalar>
struct TrainOptions {
  Scalar learning_rate = Scalar(0.01);  ///< η > 0, used by `train(target)`
  Scalar momentum = Scalar(0);          ///< β ∈ [0, 1)
  Scalar weight_decay = Scalar(0);      ///< λ ≥ 0, L2 on weights, not on biases
  Scalar gradient_clip = Scalar(0);     ///< max ‖g‖ over V and W together; 0 = off

  /// Real-time safe.
  ParamError validate() const noexcept {
    if (auto e = check_positive("learning_rate", learning_rate); !e.ok()) return e;
    if (!(std::isfinite(momentum) && momentum >= Scalar(0) && momentum < Scalar(1)))
      return ParamError{"momentum", double(momentum), "a value in [0, 1)"};
    if (auto e = check_nonnegative("weight_decay", weight_decay); !e.ok()) return e;
    if (auto e = check_nonnegative("gradient_clip", gradient_clip); !e.ok()) return e;
    return ParamError{};
  }
};

/// Per-component affine normalisation y = (x − offset) ⊙ scale. Real-time safe.
template <class Scalar, int N>
struct AffineMap {
  /// A vector of N Scalars.
  using Vector = Eigen::Matrix<Scalar, N, 1>;
  /// subtracted first
  Vector offset = Vector::Zero();
  /// then multiplied, entry by entry
  Vector scale = Vector::Ones();

  /// Maps [lo, hi] onto [−1, 1] per component (requires lo < hi; not checked).
  static AffineMap from_range(const Vector& lo, const Vector& hi) noexcept {
    AffineMap m;
    m.offset = Scalar(0.5) * (lo + hi);
    m.scale = (Scalar(2) / (hi - lo).array()).matrix();
    return m;
  }
  /// Real-time safe.
  Vector apply(const Vector& x) const noexcept { return (x - offset).cwiseProduct(scale); }
  /// Inverse of apply (requires non-zero scale). Real-time safe.
  Vector invert(const Vector& y) const noexcept { return y.cwiseQuotient(scale) + offset; }
};

namespace detail {

/// The hidden layer of a sigmoid network: z = σ(b) = 1/(1+e^(−b)) and
/// σ'(b) = z (1 − z). e^(−b) = +inf gives 0, e^(−b) = 0 gives 1, never NaN.
/// Shared by SigmoidNet and FierroLewisNet. Real-time safe.
template <class Scalar, int Hidden, class Z, class D>
void sigmoid_layer(const Eigen::Matrix<Scalar, Hidden, 1>& b, Eigen::MatrixBase<Z>& z,
                   Eigen::MatrixBase<D>& dsig) noexcept {
  Eigen::Array<Scalar, Hidden, 1> e_minus_b;
  exp_negated<Scalar, Hidden>(b.data(), e_minus_b.data());
  z = (Scalar(1) + e_minus_b).inverse().matrix();
  dsig = (z.array() * (Scalar(1) - z.array())).matrix();
}

/// The forward pass up to the output layer's input, with the weights in
/// SigmoidNet's layout (V: Hidden×(In+1), W: Out×(Hidden+1), column 0 the
/// biases): x̄ = [1, x], b = V x̄, z̄ = [1, σ(b)], σ'(b) and a = W z̄.
/// Shared by SigmoidNet and FierroLewisNet. Real-time safe.
template <class Scalar, int In, int Hidden, int Out, class WV, class WW>
void hidden_forward(const WV& V, const WW& W, const Eigen::Matrix<Scalar, In, 1>& x,
                    Eigen::Matrix<Scalar, In + 1, 1>& xbar, Eigen::Matrix<Scalar, Hidden, 1>& b,
                    Eigen::Matrix<Scalar, Hidden + 1, 1>& zbar, Eigen::Matrix<Scalar, Hidden, 1>& dsig,
                    Eigen::Matrix<Scalar, Out, 1>& a) noexcept {
  xbar(0) = Scalar(1);
  xbar.template tail<In>() = x;
  b.noalias() = V.lazyProduct(xbar);
  zbar(0) = Scalar(1);
  auto z = zbar.template tail<Hidden>();
  sigmoid_layer<Scalar, Hidden>(b, z, dsig);
  a.noalias() = W.lazyProduct(zbar);
}

}  // namespace detail

/// Two-layer sigmoid network In → Hidden → Out (see the file comment).
///
/// Usage per control period: `forward(x)`, read `output()`, optionally
/// `jacobian(J)`; once the target is known, `train(target)` adjusts the
/// weights at the activations of that same forward pass.
template <class Scalar, int In, int Hidden, int Out, OutputKind Kind = OutputKind::linear>
class SigmoidNet {
  static_assert(std::is_floating_point_v<Scalar>, "SigmoidNet needs a floating-point Scalar");
  static_assert(In > 0 && Hidden > 0 && Out > 0, "SigmoidNet sizes must be positive");

 public:
  /// In, the number of inputs.
  static constexpr int kInputs = In;
  /// Hidden, the number of sigmoid units.
  static constexpr int kHidden = Hidden;
  /// Out, the number of outputs.
  static constexpr int kOutputs = Out;
  /// Kind, the output layer.
  static constexpr OutputKind kKind = Kind;

  /// x, the input.
  using Input = Eigen::Matrix<Scalar, In, 1>;
  /// y, the output.
  using Output = Eigen::Matrix<Scalar, Out, 1>;
  /// A vector of one value per hidden unit.
  using HiddenVector = Eigen::Matrix<Scalar, Hidden, 1>;
  /// Hidden × (In+1), column-major: b = V x̄ is a sum of contiguous columns.
  using WeightsV = Eigen::Matrix<Scalar, Hidden, In + 1>;
  /// Out × (Hidden+1), row-major: a = W z̄ and backprop walk contiguous rows.
  using WeightsW = Eigen::Matrix<Scalar, Out, Hidden + 1, Eigen::RowMajor>;
  /// ∂y/∂x, Out × In.
  using Jacobian = Eigen::Matrix<Scalar, Out, In>;
  /// The columns ∂y/∂x_j of Count chosen inputs.
  template <int Count>
  using JacobianColumns = Eigen::Matrix<Scalar, Out, Count>;
  /// The SGD settings.
  using Options = TrainOptions<Scalar>;

  /// Linear output. Weights are `initialize(0, 0)` (seed 0, Xavier-like
  /// scale). Throws InvalidParameter on invalid options. Not real-time safe.
  template <OutputKind K = Kind, std::enable_if_t<K == OutputKind::linear, int> = 0>
  explicit SigmoidNet(const Options& options = Options{}) {
    set_train_options(options);
    initialize(0, Scalar(0));
  }

  /// Scaled-sigmoid output with per-output range [lo, hi] (finite, lo < hi).
  /// Weights are `initialize(0, 0)`. Throws InvalidParameter. Not real-time safe.
  template <OutputKind K = Kind, std::enable_if_t<K == OutputKind::scaled_sigmoid, int> = 0>
  SigmoidNet(const Output& lo, const Output& hi, const Options& options = Options{}) {
    throw_if_invalid(validate_range(lo, hi));
    lo_ = lo;
    hi_ = hi;
    span_ = hi - lo;
    set_train_options(options);
    initialize(0, Scalar(0));
  }

  // ---- configuration (not real-time safe: these throw on invalid input) ----

  /// First problem with a scaled-sigmoid range, or ok. Real-time safe.
  static ParamError validate_range(const Output& lo, const Output& hi) noexcept {
    for (int o = 0; o < Out; ++o) {
      if (!std::isfinite(lo(o))) return ParamError{"range.lo", double(lo(o)), "a finite number"};
      if (!std::isfinite(hi(o))) return ParamError{"range.hi", double(hi(o)), "a finite number"};
      const Scalar span = hi(o) - lo(o);
      if (!(std::isfinite(span) && span > Scalar(0)))
        return ParamError{"range.hi", double(hi(o)), "a value > range.lo with hi - lo finite"};
    }
    return ParamError{};
  }

  /// Replaces the SGD settings (validated; throws InvalidParameter). Keeps
  /// the momentum state. Not real-time safe.
  void set_train_options(const Options& options) {
    throw_if_invalid(options.validate());
    opts_ = options;
  }
  /// The SGD settings in use.
  const Options& train_options() const noexcept { return opts_; }

  /// Per-output loss weights ω (finite, ≥ 0; default all ones). Throws
  /// InvalidParameter. Not real-time safe.
  void set_output_weights(const Output& w) {
    for (int o = 0; o < Out; ++o) throw_if_invalid(check_nonnegative("output_weights", w(o)));
    out_weight_ = w;
  }
  /// The per-output loss weights ω.
  const Output& output_weights() const noexcept { return out_weight_; }

  /// Scaled-sigmoid range (for linear output: lo = 0, hi = 1, unused).
  const Output& range_lo() const noexcept { return lo_; }
  /// The upper end of the range.
  const Output& range_hi() const noexcept { return hi_; }

  /// Replaces the scaled-sigmoid range (finite, lo < hi; throws
  /// InvalidParameter, leaving the net unchanged). Invalidates the last
  /// forward. Not real-time safe.
  template <OutputKind K = Kind, std::enable_if_t<K == OutputKind::scaled_sigmoid, int> = 0>
  void set_range(const Output& lo, const Output& hi) {
    throw_if_invalid(validate_range(lo, hi));
    lo_ = lo;
    hi_ = hi;
    span_ = hi - lo;
    valid_ = false;
  }

  // ---- weights ----

  /// Deterministic initialisation: every weight and bias uniform in
  /// [−s, s) from splitmix64(seed), drawn V row by row then W row by row
  /// (identical streams for float and double). s = scale if scale > 0 and
  /// finite, otherwise the Xavier-like 1/sqrt(fan_in) per layer
  /// (fan_in = In for V, Hidden for W). Resets momentum and invalidates the
  /// last forward. Real-time safe.
  void initialize(std::uint64_t seed, Scalar scale) noexcept {
    const bool given = std::isfinite(scale) && scale > Scalar(0);
    const double sv = given ? double(scale) : 1.0 / std::sqrt(double(In));
    const double sw = given ? double(scale) : 1.0 / std::sqrt(double(Hidden));
    detail::SplitMix64 rng{seed};
    for (int h = 0; h < Hidden; ++h)
      for (int c = 0; c <= In; ++c) V_(h, c) = Scalar(sv * rng.symmetric());
    for (int o = 0; o < Out; ++o)
      for (int c = 0; c <= Hidden; ++c) W_(o, c) = Scalar(sw * rng.symmetric());
    reset_state();
  }

  /// V, the hidden-layer weights (column 0 the biases).
  const WeightsV& V() const noexcept { return V_; }
  /// W, the output-layer weights (column 0 the biases).
  const WeightsW& W() const noexcept { return W_; }

  /// Replace V (all entries finite; throws InvalidParameter otherwise,
  /// leaving the net unchanged). Resets momentum and invalidates the last
  /// forward. Not real-time safe (may throw).
  void set_V(const WeightsV& V) {
    throw_if_invalid(check_weights("V", V));
    V_ = V;
    reset_state();
  }
  /// As set_V, for W.
  void set_W(const WeightsW& W) {
    throw_if_invalid(check_weights("W", W));
    W_ = W;
    reset_state();
  }
  /// Both at once; neither is changed unless both are finite.
  void set_weights(const WeightsV& V, const WeightsW& W) {
    throw_if_invalid(check_weights("V", V));
    throw_if_invalid(check_weights("W", W));
    V_ = V;
    W_ = W;
    reset_state();
  }

  /// Zeroes the momentum velocity. Real-time safe.
  void reset_momentum() noexcept {
    vel_V_.setZero();
    vel_W_.setZero();
  }

  // ---- real-time steps ----

  /// Computes and stores all activations for input x. If x has a NaN/Inf
  /// (or is so large that V x̄ overflows to NaN), returns
  /// fault_invalid_input, sets the output to zero and invalidates the
  /// activations (jacobian/train then fault too). Real-time safe.
  Status forward(const Input& x) noexcept {
    if (!all_finite(x)) {
      y_.setZero();
      valid_ = false;
      return Status::fault_invalid_input;
    }
    detail::hidden_forward<Scalar, In, Hidden, Out>(V_, W_, x, xbar_, b_, zbar_, dsig_, a_);
    if constexpr (Kind == OutputKind::linear) {
      y_ = a_;
    } else {
      Eigen::Array<Scalar, Out, 1> e_minus_a;
      detail::exp_negated<Scalar, Out>(a_.data(), e_minus_a.data());
      const Eigen::Array<Scalar, Out, 1> s = (Scalar(1) + e_minus_a).inverse();
      y_ = (lo_.array() + span_.array() * s).matrix();
      dout_ = (span_.array() * s * (Scalar(1) - s)).matrix();
    }
    // Finite but absurd inputs can overflow V x̄ to inf − inf = NaN.
    if (!all_finite(y_)) {
      y_.setZero();
      valid_ = false;
      return Status::fault_invalid_input;
    }
    valid_ = true;
    return Status::ok;
  }

  /// Output of the last forward (zero after a faulted forward). Real-time safe.
  const Output& output() const noexcept { return y_; }
  /// Hidden activations z of the last forward (a view into z̄). Real-time safe.
  auto hidden() const noexcept { return zbar_.template tail<Hidden>(); }
  /// True when the stored activations belong to a successful forward with
  /// the current weights (false after a fault, set_*, initialize, from_text).
  bool has_forward() const noexcept { return valid_; }

  /// Analytic input Jacobian ∂y/∂x at the last forward:
  /// diag(σ_out'(a)) · W[:,1:] · diag(σ'(b)) · V[:,1:]. Returns
  /// fault_invalid_input (J zero) if there is no valid forward. Real-time
  /// safe; coefficient loops via lazyProduct, never Eigen's GEMM path.
  Status jacobian(Jacobian& J) const noexcept { return jacobian_columns<0, In>(J); }

  /// Columns First..First+Count−1 of the Jacobian only (e.g. ∂y/∂x[0:2]);
  /// costs Count/In of the full Jacobian. Real-time safe.
  template <int First, int Count>
  Status jacobian_columns(JacobianColumns<Count>& J) const noexcept {
    static_assert(First >= 0 && Count > 0 && First + Count <= In, "column range out of bounds");
    if (!valid_) {
      J.setZero();
      return Status::fault_invalid_input;
    }
    // M = diag(σ_out') · W[:,1:] · diag(σ'), Out × Hidden, rows contiguous.
    Eigen::Matrix<Scalar, Out, Hidden, Hidden == 1 ? Eigen::ColMajor : Eigen::RowMajor> M;
    if constexpr (Kind == OutputKind::linear) {
      M = W_.template rightCols<Hidden>() * dsig_.asDiagonal();
    } else {
      M = dout_.asDiagonal() * W_.template rightCols<Hidden>() * dsig_.asDiagonal();
    }
    J.noalias() = M.lazyProduct(V_.template middleCols<Count>(1 + First));
    return Status::ok;
  }

  /// L_data = ½ Σ ω_o (y_o − t_o)² at the last forward; NaN if there is no
  /// valid forward or the target is not finite. Real-time safe.
  Scalar loss(const Output& target) const noexcept {
    if (!valid_ || !all_finite(target)) return std::numeric_limits<Scalar>::quiet_NaN();
    return Scalar(0.5) * (out_weight_.array() * (y_ - target).array().square()).sum();
  }

  /// Gradient of L_data (no weight decay) w.r.t. V and W at the last
  /// forward, written to dV, dW. Returns fault_invalid_input (dV, dW zero)
  /// if there is no valid forward or target or gradient is not finite.
  /// Real-time safe.
  Status loss_gradient(const Output& target, WeightsV& dV, WeightsW& dW) const noexcept {
    Output d_out;
    HiddenVector d_h;
    if (valid_ && all_finite(target) && backprop(target, d_out, d_h)) {
      dW.noalias() = d_out * zbar_.transpose();
      dV.noalias() = d_h * xbar_.transpose();
      if (all_finite(dV) && all_finite(dW)) return Status::ok;
    }
    dV.setZero();
    dW.setZero();
    return Status::fault_invalid_input;
  }

  /// One SGD step with the configured learning rate. Real-time safe.
  Status train(const Output& target) noexcept { return train(target, opts_.learning_rate); }

  /// One SGD step (momentum, weight decay, clipping from train_options())
  /// with learning rate η (finite, ≥ 0) at the activations of the last
  /// forward. If there is no valid forward, the target, η or the gradient is
  /// not finite, or a weight could leave [−max/8, max/8] (a conservative
  /// overflow guard: bounds are tracked as scalars, so the check costs
  /// O(Hidden)), returns fault_invalid_input and leaves weights and
  /// momentum unchanged. Each layer's update is one fused rank-1 pass. A
  /// successful step invalidates the activations (they belong to the old
  /// weights): forward again before the next jacobian/train. output() keeps
  /// the pre-step prediction. Real-time safe: no allocation, noexcept.
  Status train(const Output& target, Scalar learning_rate) noexcept {
    clipped_ = false;
    if (!valid_ || !all_finite(target) || !(std::isfinite(learning_rate) && learning_rate >= 0))
      return Status::fault_invalid_input;
    Output d_out;
    HiddenVector d_h;
    if (!backprop(target, d_out, d_h)) return Status::fault_invalid_input;

    // The data gradient is rank one per layer (δ_h x̄ᵀ, δ_out z̄ᵀ), so its
    // norm and a bound on its entries cost O(Hidden), and the update is a
    // single fused pass over each weight matrix with no gradient buffer.
    const Scalar lambda = opts_.weight_decay;
    const Scalar beta = opts_.momentum;
    Scalar eta = learning_rate;
    if (opts_.gradient_clip > Scalar(0)) {
      // ‖δ x̄ᵀ + λ V̂‖² = ‖δ‖²‖x̄‖² + 2λ δᵀ V̂ x̄ + λ²‖V̂‖²,  V̂ x̄ = b − V[:,0]
      Scalar n2 = d_h.squaredNorm() * xbar_.squaredNorm() + d_out.squaredNorm() * zbar_.squaredNorm();
      if (lambda > Scalar(0)) {
        n2 += Scalar(2) * lambda * (d_h.dot(b_ - V_.col(0)) + d_out.dot(a_ - W_.col(0)));
        n2 += lambda * lambda *
              (V_.template rightCols<In>().squaredNorm() + W_.template rightCols<Hidden>().squaredNorm());
      }
      const Scalar norm = std::sqrt(n2 > Scalar(0) ? n2 : Scalar(0));
      if (!std::isfinite(norm)) return Status::fault_invalid_input;
      if (norm > opts_.gradient_clip) {
        eta *= opts_.gradient_clip / norm;
        clipped_ = true;
      }
    }

    // Overflow guard without touching the weights: bound every step entry
    // |u| ≤ β max|u_prev| + η (max|g_data| + λ max|w|) and require
    // max|w| + max|u| ≤ max()/8. The bounds are upper bounds tracked as
    // scalars and refreshed exactly only when they grow large.
    const Scalar g_V = d_h.cwiseAbs().maxCoeff() * xbar_.cwiseAbs().maxCoeff();
    const Scalar g_W = d_out.cwiseAbs().maxCoeff();  // max|z̄| = 1
    auto step_bounds = [&](Scalar& uV, Scalar& uW) {
      uV = beta * vel_bound_V_ + eta * (g_V + lambda * bound_V_);
      uW = beta * vel_bound_W_ + eta * (g_W + lambda * bound_W_);
      return bound_V_ + uV <= kSafeMagnitude && bound_W_ + uW <= kSafeMagnitude;
    };
    Scalar uV, uW;
    if (!step_bounds(uV, uW)) {
      refresh_bounds();
      if (!step_bounds(uV, uW)) {
        clipped_ = false;
        return Status::fault_invalid_input;
      }
    }

    // Apply u = β u_prev − η (g + λ ŵ), w += u (β = 0: plain SGD, no velocity).
    const HiddenVector s_h = -eta * d_h;
    const Output s_out = -eta * d_out;
    const Scalar shrink = eta * lambda;
    if (beta == Scalar(0)) {
      if (shrink == Scalar(0)) {
        V_.noalias() += s_h * xbar_.transpose();
        W_.noalias() += s_out * zbar_.transpose();
      } else {
        V_.col(0) += s_h;
        for (int k = 1; k <= In; ++k) V_.col(k) = (Scalar(1) - shrink) * V_.col(k) + xbar_(k) * s_h;
        for (int o = 0; o < Out; ++o) {
          W_(o, 0) += s_out(o);
          W_.row(o).template tail<Hidden>() = (Scalar(1) - shrink) * W_.row(o).template tail<Hidden>() +
                                              s_out(o) * zbar_.template tail<Hidden>().transpose();
        }
      }
    } else {
      vel_V_.col(0) = beta * vel_V_.col(0) + s_h;
      V_.col(0) += vel_V_.col(0);
      for (int k = 1; k <= In; ++k) {
        vel_V_.col(k) = beta * vel_V_.col(k) + xbar_(k) * s_h - shrink * V_.col(k);
        V_.col(k) += vel_V_.col(k);
      }
      for (int o = 0; o < Out; ++o) {
        vel_W_(o, 0) = beta * vel_W_(o, 0) + s_out(o);
        W_(o, 0) += vel_W_(o, 0);
        vel_W_.row(o).template tail<Hidden>() = beta * vel_W_.row(o).template tail<Hidden>() +
                                                s_out(o) * zbar_.template tail<Hidden>().transpose() -
                                                shrink * W_.row(o).template tail<Hidden>();
        W_.row(o).template tail<Hidden>() += vel_W_.row(o).template tail<Hidden>();
      }
      vel_bound_V_ = uV;
      vel_bound_W_ = uW;
    }
    bound_V_ += uV;
    bound_W_ += uW;
    // The activations still describe the forward pass at the old weights:
    // forward again before the next jacobian/train.
    valid_ = false;
    return Status::ok;
  }

  /// True if the last successful train() had its gradient clipped. Real-time safe.
  bool last_step_clipped() const noexcept { return clipped_; }

 private:
  template <class M>
  static ParamError check_weights(const char* key, const M& m) noexcept {
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      const Scalar v = m.data()[i];
      if (!std::isfinite(v)) return ParamError{key, double(v), "all entries finite"};
    }
    return ParamError{};
  }

  void reset_state() noexcept {
    reset_momentum();
    refresh_bounds();
    valid_ = false;
    clipped_ = false;
  }

  /// Exact max |entry| of the weights and velocities (one pass each).
  void refresh_bounds() noexcept {
    bound_V_ = V_.cwiseAbs().maxCoeff();
    bound_W_ = W_.cwiseAbs().maxCoeff();
    vel_bound_V_ = vel_V_.cwiseAbs().maxCoeff();
    vel_bound_W_ = vel_W_.cwiseAbs().maxCoeff();
  }

  /// δ_out = ω ⊙ (y − t) ⊙ σ_out'(a),  δ_h = (W[:,1:]ᵀ δ_out) ⊙ σ'(b);
  /// false if either is not finite.
  bool backprop(const Output& target, Output& d_out, HiddenVector& d_h) const noexcept {
    d_out = (out_weight_.array() * (y_ - target).array()).matrix();
    if constexpr (Kind == OutputKind::scaled_sigmoid) d_out.array() *= dout_.array();
    if (!all_finite(d_out)) return false;
    // Accumulated over contiguous rows of the row-major W.
    d_h = d_out(0) * W_.row(0).template tail<Hidden>().transpose();
    for (int o = 1; o < Out; ++o) d_h += d_out(o) * W_.row(o).template tail<Hidden>().transpose();
    d_h.array() *= dsig_.array();
    return all_finite(d_h);
  }

  // Parameters.
  WeightsV V_;
  WeightsW W_;
  Output lo_ = Output::Zero();
  Output hi_ = Output::Ones();
  Output span_ = Output::Ones();  ///< hi − lo, cached for forward
  Output out_weight_ = Output::Ones();
  Options opts_;
  // Momentum velocity.
  WeightsV vel_V_ = WeightsV::Zero();
  WeightsW vel_W_ = WeightsW::Zero();
  // Upper bounds on max |entry| of V, W and of the last step (overflow guard).
  static constexpr Scalar kSafeMagnitude = std::numeric_limits<Scalar>::max() / Scalar(8);
  Scalar bound_V_ = Scalar(0);
  Scalar bound_W_ = Scalar(0);
  Scalar vel_bound_V_ = Scalar(0);
  Scalar vel_bound_W_ = Scalar(0);
  // Activations of the last forward.
  Eigen::Matrix<Scalar, In + 1, 1> xbar_ = Eigen::Matrix<Scalar, In + 1, 1>::Zero();
  HiddenVector b_ = HiddenVector::Zero();
  Eigen::Matrix<Scalar, Hidden + 1, 1> zbar_ = Eigen::Matrix<Scalar, Hidden + 1, 1>::Zero();
  HiddenVector dsig_ = HiddenVector::Zero();  ///< σ'(b)
  Output a_ = Output::Zero();
  Output y_ = Output::Zero();
  Output dout_ = Output::Ones();  ///< σ_out'(a); stays 1 for linear output
  bool valid_ = false;
  bool clipped_ = false;
};

}  // namespace backstep
