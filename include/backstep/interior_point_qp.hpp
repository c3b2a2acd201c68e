// Floor 1: a dense convex QP with bounds on the variables and on their
// differences, solved by a primal-dual interior-point method with a fixed
// worst-case iteration count (the real-time NMPC's QP, nmpc.hpp).
//
//   min ½ xᵀ H x + gᵀ x   over x ∈ ℝⁿ,  H symmetric positive definite
//   s.t. l_j ≤ x_j ≤ u_j                          (every j)
//        d_j ≤ x_j − x_{j−lag} ≤ e_j              (j ≥ lag)
// Any bound may be ±∞ (no constraint). In the NMPC x holds the inputs of
// the horizon stage by stage, lag = 2, and the differences are the rates.
//
// The method (Mehrotra's predictor–corrector): each of the ≤ 4n one-sided
// rows c_iᵀ x ≥ b_i gets a slack s_i = c_iᵀ x − b_i > 0 and a multiplier
// z_i > 0; an iteration linearises the KKT conditions
//   H x + g − Cᵀ z = 0,  C x − b − s = 0,  s_i z_i = σ μ
// and eliminates s and z, which leaves one symmetric positive-definite
// system (H + Cᵀ diag(z/s) C) Δx = r. C has one or two entries a row, so
// forming that matrix costs O(n) on top of H; its Cholesky factor (n³/3)
// serves both the affine (predictor) and the centred (corrector)
// direction. The step keeps s and z positive (fraction to the boundary
// 0.995). It stops when the dual residual, the primal residual and the
// mean complementarity μ = sᵀz/m are all within the tolerance (scaled by
// 1 + ‖g‖∞), or after max_iterations: a guaranteed worst-case cost.
//
// Real-time safe: every size is a template argument, the workspace is
// the object's, solve() is noexcept, allocates nothing and returns a
// status on every exit; x is never left non-finite.
#pragma once

#include <Eigen/Cholesky>

#include "backstep/types.hpp"

namespace backstep {

/// The data of the QP in the file comment: n variables, differences at lag.
template <class Scalar, int n>
struct DifferenceBoundQp {
  /// An n-vector of Scalar.
  using Vector = Eigen::Matrix<Scalar, n, 1>;
  Eigen::Matrix<Scalar, n, n> hessian = Eigen::Matrix<Scalar, n, n>::Identity();  ///< H (symmetric, > 0)
  Vector gradient = Vector::Zero();  ///< g
  Vector lower = Vector::Constant(-std::numeric_limits<Scalar>::infinity());       ///< l (−∞: none)
  Vector upper = Vector::Constant(std::numeric_limits<Scalar>::infinity());        ///< u (+∞: none)
  Vector diff_lower = Vector::Constant(-std::numeric_limits<Scalar>::infinity());  ///< d_j, j ≥ lag (−∞: none)
  Vector diff_upper = Vector::Constant(std::numeric_limits<Scalar>::infinity());   ///< e_j, j ≥ lag (+∞: none)
  int lag = 1;  ///< the differences are x_j − x_{j−lag} (1 ≤ lag < n)
};

/// How a QP solve ended.
enum class QpStatus : std::uint8_t {
  converged,        ///< KKT conditions met to the tolerance
  iteration_limit,  ///< max_iterations reached first: x is the last interior iterate, not optimal
  not_convex,       ///< the Cholesky factorisation failed (H not positive definite, or overflow)
  not_finite,       ///< a non-finite datum or iterate: x is the starting point (zero)
};

/// What one solve did.
template <class Scalar>
struct QpResult {
  QpStatus status = QpStatus::converged;  ///< why it stopped
  int iterations = 0;                     ///< interior-point iterations taken (≤ max_iterations)
  Scalar dual_residual = Scalar(0);       ///< ‖H x + g − Cᵀ z‖∞ at exit
  Scalar primal_residual = Scalar(0);     ///< ‖C x − b − s‖∞ at exit
  Scalar complementarity = Scalar(0);     ///< μ = sᵀ z / m at exit
};

/// The interior-point solver of the file comment, with its workspace.
template <class Scalar, int n>
class InteriorPointQp {
 public:
  /// An n-vector of Scalar.
  using Vector = Eigen::Matrix<Scalar, n, 1>;
  /// The four kinds of one-sided rows, one column each: x ≥ l, −x ≥ −u, Dx ≥ d, −Dx ≥ −e.
  using Rows = Eigen::Array<Scalar, n, 4>;

  /// Solve `qp` from x = 0 into x() with at most max_iterations iterations,
  /// stopping at `tolerance`. Real-time safe.
  QpResult<Scalar> solve(const DifferenceBoundQp<Scalar, n>& qp, int max_iterations, Scalar tolerance) noexcept {
    QpResult<Scalar> r;
    x_.setZero();
    lag_ = qp.lag < 1 ? 1 : (qp.lag >= n ? n - 1 : qp.lag);
    if (!all_finite(qp.hessian) || !all_finite(qp.gradient) || qp.lower.array().isNaN().any() ||
        qp.upper.array().isNaN().any() || qp.diff_lower.array().isNaN().any() || qp.diff_upper.array().isNaN().any()) {
      r.status = QpStatus::not_finite;
      return r;
    }
    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    bound_.col(0) = qp.lower.array();
    bound_.col(1) = -qp.upper.array();
    bound_.col(2) = qp.diff_lower.array();
    bound_.col(3) = -qp.diff_upper.array();
    bound_.block(0, 2, lag_, 2).setConstant(-inf);  // no difference below lag
    active_ = (bound_ > -inf).template cast<Scalar>();
    bound_ = active_ * bound_.cwiseMax(Scalar(-1) / std::numeric_limits<Scalar>::epsilon());  // inactive: 0
    const Scalar m = active_.sum();
    const Scalar scale = Scalar(1) + qp.gradient.template lpNorm<Eigen::Infinity>();
    // Start: x = 0, slacks at least 1 (so far inside), multipliers 1; inactive rows s = 1, z = 0.
    rows_of(x_, cx_);
    s_ = (cx_ - bound_).cwiseMax(Scalar(1));
    s_ = active_ * s_ + (Scalar(1) - active_);
    z_ = active_;
    for (r.iterations = 0;; ++r.iterations) {
      // Residuals.
      transpose_rows(z_, ctz_);
      rd_.noalias() = qp.hessian * x_;
      rd_ += qp.gradient - ctz_;
      rp_ = active_ * (cx_ - bound_ - s_);
      r.dual_residual = rd_.template lpNorm<Eigen::Infinity>();
      r.primal_residual = rp_.abs().maxCoeff();
      const Scalar mu = m > 0 ? (s_ * z_).sum() / m : Scalar(0);
      r.complementarity = mu;
      if (!is_finite(r.dual_residual) || !is_finite(r.primal_residual) || !is_finite(mu)) {
        x_.setZero();
        r.status = QpStatus::not_finite;
        return r;
      }
      if (r.dual_residual <= tolerance * scale && r.primal_residual <= tolerance * (Scalar(1) + bound_.abs().maxCoeff()) &&
          mu <= tolerance * scale) {
        r.status = QpStatus::converged;
        return r;
      }
      if (r.iterations >= max_iterations) {
        r.status = QpStatus::iteration_limit;
        return r;
      }
      // The reduced system H + Cᵀ diag(z/s) C.
      d_ = active_ * z_ / s_;
      phi_ = qp.hessian;
      phi_.diagonal() += (d_.col(0) + d_.col(1)).matrix();
      for (int j = lag_; j < n; ++j) {
        const Scalar w = d_(j, 2) + d_(j, 3);
        phi_(j, j) += w;
        phi_(j - lag_, j - lag_) += w;
        phi_(j, j - lag_) -= w;
        phi_(j - lag_, j) -= w;
      }
      llt_.compute(phi_);
      if (llt_.info() != Eigen::Success) {
        // Near the boundary z/s grows without bound on the active rows, and two active rows on
        // one variable (a box and a difference) can make rounding break the positive
        // definiteness of the matrix: once, a diagonal shift of the size of that rounding (the
        // step is then inexact Newton; the residuals, computed from the data, still decide
        // convergence). A second failure is a matrix that is not positive definite.
        phi_.diagonal().array() += Scalar(64) * std::numeric_limits<Scalar>::epsilon() * phi_.diagonal().maxCoeff();
        llt_.compute(phi_);
      }
      if (llt_.info() != Eigen::Success) {
        x_.setZero();
        r.status = QpStatus::not_convex;
        return r;
      }
      // Predictor: the affine direction (σ = 0).
      rc_ = -s_ * z_;
      direction();
      const Scalar a_aff = step_to_boundary(Scalar(1));
      const Scalar mu_aff = m > 0 ? ((s_ + a_aff * ds_) * (z_ + a_aff * dz_)).sum() / m : Scalar(0);
      const Scalar ratio = mu > 0 ? mu_aff / mu : Scalar(0);
      const Scalar sigma = ratio * ratio * ratio;
      // Corrector: centring σ μ and the second-order term Δs_aff Δz_aff.
      rc_ = active_ * (sigma * mu - s_ * z_ - ds_ * dz_);
      direction();
      const Scalar a = step_to_boundary(Scalar(0.995));
      x_ += a * dx_;
      s_ += a * ds_;
      z_ += a * dz_;
      s_ = active_ * s_ + (Scalar(1) - active_);
      z_ = active_ * z_;
      rows_of(x_, cx_);
    }
  }

  /// The solution (or the last iterate) of the last solve.
  const Vector& x() const noexcept { return x_; }
  /// The multipliers of the rows x ≥ l, −x ≥ −u, Dx ≥ d, −Dx ≥ −e (zero for absent bounds).
  const Rows& multipliers() const noexcept { return z_; }

 private:
  // cx = C x, row kind by column: x, −x, Dx, −Dx.
  void rows_of(const Vector& x, Rows& cx) const noexcept {
    cx.col(0) = x.array();
    cx.col(1) = -x.array();
    cx.col(2).head(lag_).setZero();
    cx.col(2).tail(n - lag_) = x.array().tail(n - lag_) - x.array().head(n - lag_);
    cx.col(3) = -cx.col(2);
  }

  // out = Cᵀ w.
  void transpose_rows(const Rows& w, Vector& out) const noexcept {
    out = (w.col(0) - w.col(1)).matrix();
    for (int j = lag_; j < n; ++j) {
      const Scalar t = w(j, 2) - w(j, 3);
      out[j] += t;
      out[j - lag_] -= t;
    }
  }

  // The Newton direction for the complementarity right-hand side rc_.
  void direction() noexcept {
    tmp_ = active_ * (rc_ - z_ * rp_) / s_;
    transpose_rows(tmp_, dx_);
    dx_ -= rd_;
    llt_.solveInPlace(dx_);
    rows_of(dx_, ds_);
    ds_ = active_ * (ds_ + rp_);
    dz_ = active_ * (rc_ - z_ * ds_) / s_;
  }

  // The longest step in (0, 1] that keeps s and z ≥ (1 − τ) of themselves, times τ.
  Scalar step_to_boundary(Scalar tau) const noexcept {
    Scalar a = Scalar(1);
    for (int c = 0; c < 4; ++c)
      for (int j = 0; j < n; ++j) {
        if (active_(j, c) == Scalar(0)) continue;
        if (ds_(j, c) < Scalar(0)) a = std::min(a, -tau * s_(j, c) / ds_(j, c));
        if (dz_(j, c) < Scalar(0)) a = std::min(a, -tau * z_(j, c) / dz_(j, c));
      }
    return a;
  }

  int lag_ = 1;
  Vector x_ = Vector::Zero(), dx_ = Vector::Zero(), rd_ = Vector::Zero(), ctz_ = Vector::Zero();
  Rows bound_ = Rows::Zero(), active_ = Rows::Zero(), s_ = Rows::Ones(), z_ = Rows::Zero();
  Rows cx_ = Rows::Zero(), rp_ = Rows::Zero(), rc_ = Rows::Zero(), d_ = Rows::Zero();
  Rows ds_ = Rows::Zero(), dz_ = Rows::Zero(), tmp_ = Rows::Zero();
  Eigen::Matrix<Scalar, n, n> phi_ = Eigen::Matrix<Scalar, n, n>::Identity();
  Eigen::LLT<Eigen::Matrix<Scalar, n, n>> llt_;
};

}  // namespace backstep
