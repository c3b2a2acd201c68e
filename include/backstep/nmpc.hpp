// Floor 3: the nonlinear MPC of nmpc_settings.hpp solved in the real-time
// core by real-time iteration ("nmpc-rti"; the CasADi/IPOPT one in
// bindings/python/backstep/nmpc.py is its reference).
//
// The problem is the one nmpc_settings.hpp writes out: states q_k, inputs
// u_k = [v_k, ω_k], k = 0 … N−1, q_k+1 the RK4 step of the unicycle over h
// (unicycle_rk4.hpp), the same cost, the bounds |v| ≤ v_max, |ω| ≤ ω_max
// and the rate bounds |u_k − u_k−1| ≤ [a_max, α_max] h from u_−1, the last
// command. It is condensed: the states are functions of q_0 and of the
// inputs U = [u_0 … u_N−1] (2N variables), with G_k = ∂q_k/∂U from
//   G_k+1 = A_k G_k + B_k E_k        (A_k, B_k: the RK4 step's Jacobians)
// and each iteration is one Gauss–Newton SQP step: the cost is a sum of
// squared residuals (2(1 − cos e) = (2 sin(e/2))², the input terms linear),
// so its Gauss–Newton Hessian
//   H = Σ_k G_kᵀ M_k G_k + R,   M_k = w_k diag(2 q_p, 2 q_p, q_θ (1 + cos e_θ,k))
// (w_k = h, and h + w_N at k = N; R the input terms' constant Hessian) is
// positive semidefinite by construction and needs no second derivatives,
// while the gradient is exact, so a fixed point of the iteration is a KKT
// point of the NLP, the point IPOPT finds. The QP in the step ΔU,
//   min ½ ΔUᵀ H ΔU + ∇Jᵀ ΔU  s.t. the bounds and rate bounds moved by U,
// is solved by InteriorPointQp (interior_point_qp.hpp) with the rates as
// differences at lag 2 and the first rate bound folded into u_0's bounds.
//
// Real-time iteration: each solve starts from the previous solution shifted
// by one step (u_N−1 repeated), takes at most sqp_iterations SQP steps
// (one is the classical RTI), and stops early when the step is below the
// tolerance; the first solve after reset() starts from the reference
// inputs, clipped. The worst case is bounded: sqp_iterations QPs of at most
// qp_iterations interior-point iterations each, every one of fixed cost.
// A QP that fails or stops at its bound leaves the plan at the solve's start
// and the solve reports it (NmpcSolveStatus::qp_failed; the controller then holds
// its last command, as the Python reference does when IPOPT fails), and the
// next solve starts cold. The horizon N is a template parameter: every
// matrix is fixed-size and lives in the object.
#pragma once

#include <algorithm>

#include "backstep/interior_point_qp.hpp"
#include "backstep/kanayama.hpp"
#include "backstep/trajectory.hpp"
#include "backstep/unicycle_rk4.hpp"

namespace backstep {

/// The problem and the iteration bounds of the real-time NMPC (from
/// controller.nmpc.* and controller.limits, see scenario.hpp).
template <class Scalar>
struct NmpcParams {
  Scalar step = Scalar(0.05);             ///< h [s]
  Scalar position_weight = Scalar(10);    ///< q_p [1/(m² s)]
  Scalar heading_weight = Scalar(1);      ///< q_θ [1/s]
  Scalar speed_weight = Scalar(0.1);      ///< r_v [s/m²]
  Scalar turn_rate_weight = Scalar(0.1);  ///< r_ω [s/rad²]
  Scalar acceleration_weight = Scalar(0.01);           ///< r_a [s³/m²]
  Scalar angular_acceleration_weight = Scalar(0.001);  ///< r_α [s³/rad²]
  Scalar terminal_weight = Scalar(0.5);   ///< w_N [s]
  VelocityLimits<Scalar> limits;          ///< v_max, ω_max, a_max, α_max (the jerk limits are not the NMPC's)
  int sqp_iterations = 1;                 ///< Gauss–Newton SQP steps a solve at most (1: the classical RTI)
  int qp_iterations = 30;                 ///< interior-point iterations a QP at most
  Scalar tolerance = Scalar(1e-6);        ///< SQP step and QP KKT tolerance (at least 1000 ε of Scalar is used)

  /// The first invalid value, naming its key.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("controller.nmpc.step", step)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.position", position_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.heading", heading_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.speed", speed_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.turn_rate", turn_rate_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.acceleration", acceleration_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.angular_acceleration", angular_acceleration_weight)).ok())
      return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.terminal", terminal_weight)).ok()) return e;
    if (speed_weight + acceleration_weight == 0)
      return {"controller.nmpc.weights.speed", double(speed_weight),
              "> 0 when weights.acceleration is 0 (nmpc-rti needs a positive-definite input weight)"};
    if (turn_rate_weight + angular_acceleration_weight == 0)
      return {"controller.nmpc.weights.turn_rate", double(turn_rate_weight),
              "> 0 when weights.angular_acceleration is 0 (nmpc-rti needs a positive-definite input weight)"};
    if (sqp_iterations < 1 || sqp_iterations > 1000)
      return {"controller.nmpc.rti.sqp_iterations", double(sqp_iterations), "an integer in [1, 1000]"};
    if (qp_iterations < 1 || qp_iterations > 1000)
      return {"controller.nmpc.rti.qp_iterations", double(qp_iterations), "an integer in [1, 1000]"};
    if (!(e = check_positive("controller.nmpc.tolerance", tolerance)).ok()) return e;
    return limits.validate();
  }
};

/// The horizon's reference: poses at t_1 … t_N and inputs [v_r, ω_r] at t_0 … t_N−1.
template <class Scalar, int N>
struct NmpcReference {
  Eigen::Matrix<Scalar, 3, N> poses = Eigen::Matrix<Scalar, 3, N>::Zero();   ///< q_r(t_k), k = 1 … N (column k−1)
  Eigen::Matrix<Scalar, 2, N> inputs = Eigen::Matrix<Scalar, 2, N>::Zero();  ///< [v_r, ω_r](t_k), k = 0 … N−1
};

/// How a solve ended.
enum class NmpcSolveStatus : std::uint8_t {
  converged,        ///< the SQP step fell below the tolerance
  iteration_limit,  ///< sqp_iterations steps taken (the RTI's normal exit): the plan is the last iterate
  qp_failed,        ///< a QP failed or stopped at qp_iterations: the plan is the solve's start, the command should be held
  invalid_input,    ///< a non-finite pose, reference or last command: nothing changed
};

/// What a solve did.
template <class Scalar>
struct NmpcSolveInfo {
  NmpcSolveStatus status = NmpcSolveStatus::converged;  ///< why it stopped
  int sqp_iterations = 0;  ///< SQP steps taken
  int qp_iterations = 0;   ///< interior-point iterations, summed over the SQP steps
  Scalar step_norm = Scalar(0);  ///< ‖ΔU‖∞ of the last SQP step
  Scalar cost = Scalar(0);       ///< the cost at the linearisation point of the last SQP step
  /// Whether the plan may be applied (converged or at the SQP bound).
  bool usable() const noexcept {
    return status == NmpcSolveStatus::converged || status == NmpcSolveStatus::iteration_limit;
  }
};

/// The real-time NMPC of the file comment over N steps.
template <class Scalar, int N>
class NmpcRti {
 public:
  /// The number of decision variables, 2N.
  static constexpr int kVariables = 2 * N;
  /// The inputs of the horizon, u_k in column k.
  using Inputs = Eigen::Matrix<Scalar, 2, N>;
  /// The predicted states q_1 … q_N, q_k in column k−1.
  using States = Eigen::Matrix<Scalar, 3, N>;
  /// A 2N-vector (the inputs stacked stage by stage).
  using Vector = Eigen::Matrix<Scalar, kVariables, 1>;
  /// The Gauss–Newton Hessian of the condensed cost.
  using Hessian = Eigen::Matrix<Scalar, kVariables, kVariables>;

  /// Validates p (throws InvalidParameter).
  explicit NmpcRti(const NmpcParams<Scalar>& p) : p_((throw_if_invalid(p.validate()), p)) {
    tolerance_ = std::max(p_.tolerance, Scalar(1000) * std::numeric_limits<Scalar>::epsilon());
    input_hessian();
  }

  /// Forget the warm start: the next solve starts from the reference inputs. Real-time safe.
  void reset() noexcept { warm_ = false; }

  /// Plan from the measured pose q0 for `ref`, the last command being
  /// u_prev: the warm start (or the reference), then up to sqp_iterations
  /// Gauss–Newton SQP steps. Real-time safe.
  NmpcSolveInfo<Scalar> solve(const Vec3<Scalar>& q0, const NmpcReference<Scalar, N>& ref,
                              const Vec2<Scalar>& u_prev) noexcept {
    NmpcSolveInfo<Scalar> info;
    if (!all_finite(q0) || !all_finite(ref.poses) || !all_finite(ref.inputs) || !all_finite(u_prev)) {
      info.status = NmpcSolveStatus::invalid_input;
      return info;
    }
    // u_−1 inside the box, so that the constraints can be met (the last command has passed the same limits).
    const Vec2<Scalar> prev = clamp_to_box(u_prev);
    if (warm_) {
      u_.template leftCols<N - 1>() = Inputs(u_).template rightCols<N - 1>();
    } else {
      for (int k = 0; k < N; ++k) u_.col(k) = clamp_to_box(Vec2<Scalar>(ref.inputs.col(k)));
    }
    const Inputs start = u_;
    for (info.sqp_iterations = 0; info.sqp_iterations < p_.sqp_iterations;) {
      info.cost = linearize(q0, ref, prev);
      bounds(prev);
      const QpResult<Scalar> r = qp_.solve(qp_data_, p_.qp_iterations, tolerance_);
      info.qp_iterations += r.iterations;
      ++info.sqp_iterations;
      if (r.status != QpStatus::converged) {
        u_ = start;
        warm_ = false;
        info.status = NmpcSolveStatus::qp_failed;
        return info;
      }
      const Vector& du = qp_.x();
      info.step_norm = du.template lpNorm<Eigen::Infinity>();
      for (int k = 0; k < N; ++k) u_.col(k) += du.template segment<2>(2 * k);
      clip_to_constraints(prev);
      if (info.step_norm <= tolerance_) {
        info.status = NmpcSolveStatus::converged;
        break;
      }
      info.status = NmpcSolveStatus::iteration_limit;
    }
    predict(q0);
    warm_ = true;
    return info;
  }

  /// The cost of inputs U (column k: u_k) from q0 for `ref` after u_prev,
  /// the formula of nmpc_settings.hpp. Real-time safe.
  Scalar cost(const Vec3<Scalar>& q0, const NmpcReference<Scalar, N>& ref, const Vec2<Scalar>& u_prev,
              const Inputs& u) const noexcept {
    Scalar j = Scalar(0);
    Vec3<Scalar> q = q0, next;
    Vec2<Scalar> last = u_prev;
    for (int k = 0; k < N; ++k) {
      unicycle_rk4_step(q, Vec2<Scalar>(u.col(k)), p_.step, next);
      q = next;
      const Scalar w = p_.step + (k == N - 1 ? p_.terminal_weight : Scalar(0));
      const Vec2<Scalar> dp = q.template head<2>() - ref.poses.col(k).template head<2>();
      j += w * (p_.position_weight * dp.squaredNorm() + p_.heading_weight * Scalar(2) * (Scalar(1) - std::cos(q[2] - ref.poses(2, k))));
      const Vec2<Scalar> e = u.col(k) - ref.inputs.col(k);
      const Vec2<Scalar> du = (u.col(k) - last) / p_.step;
      j += p_.step * (p_.speed_weight * e[0] * e[0] + p_.turn_rate_weight * e[1] * e[1] +
                      p_.acceleration_weight * du[0] * du[0] + p_.angular_acceleration_weight * du[1] * du[1]);
      last = u.col(k);
    }
    return j;
  }

  /// At the current plan inputs(): the cost, and into gradient() and
  /// hessian() its exact gradient and Gauss–Newton Hessian over U (stage
  /// by stage, [v_0, ω_0, v_1, …]). Real-time safe.
  Scalar linearize(const Vec3<Scalar>& q0, const NmpcReference<Scalar, N>& ref, const Vec2<Scalar>& u_prev) noexcept {
    Scalar j = Scalar(0);
    Vec3<Scalar> q = q0, next;
    Mat3<Scalar> a;
    Mat32<Scalar> b;
    sens_.setZero();
    // J: the state residuals' Jacobian rows, M_k^{1/2} G_k, stacked; the gradient from M_k's residual form.
    Vector& g = qp_data_.gradient;
    g.setZero();
    for (int k = 0; k < N; ++k) {
      unicycle_rk4_step(q, Vec2<Scalar>(u_.col(k)), p_.step, next, &a, &b);
      // G_k+1 = A G_k + B E_k (only the columns of u_0 … u_k are non-zero).
      for (int c = 0; c < 2 * k; ++c) sens_.col(c) = a * sens_.col(c);
      sens_.template middleCols<2>(2 * k) = b;
      q = next;
      states_.col(k) = q;
      const Scalar w = p_.step + (k == N - 1 ? p_.terminal_weight : Scalar(0));
      const Vec2<Scalar> dp = q.template head<2>() - ref.poses.col(k).template head<2>();
      const Scalar e = q[2] - ref.poses(2, k);
      const Scalar se = std::sin(e), ce = std::cos(e);
      j += w * (p_.position_weight * dp.squaredNorm() + p_.heading_weight * Scalar(2) * (Scalar(1) - ce));
      // ∂ℓ/∂q_k and the Gauss–Newton weights.
      const Vec3<Scalar> dl(Scalar(2) * w * p_.position_weight * dp[0], Scalar(2) * w * p_.position_weight * dp[1],
                            Scalar(2) * w * p_.heading_weight * se);
      const Scalar mp = std::sqrt(Scalar(2) * w * p_.position_weight);
      const Scalar mt = std::sqrt(w * p_.heading_weight * (Scalar(1) + ce));
      g.noalias() += sens_.transpose() * dl;  // the columns after u_k are zero
      jac_.template middleRows<3>(3 * k) = sens_;
      jac_.row(3 * k) *= mp;
      jac_.row(3 * k + 1) *= mp;
      jac_.row(3 * k + 2) *= mt;
    }
    Hessian& h = qp_data_.hessian;
    h.noalias() = jac_.transpose() * jac_;
    h += input_hessian_;
    // The input terms: h r (u − u_r)² and h r_a ((u_k − u_k−1)/h)².
    const Vec2<Scalar> rw(p_.speed_weight, p_.turn_rate_weight);
    const Vec2<Scalar> ra(p_.acceleration_weight / p_.step, p_.angular_acceleration_weight / p_.step);
    Vec2<Scalar> last = u_prev;
    for (int k = 0; k < N; ++k) {
      const Vec2<Scalar> uk = u_.col(k);
      const Vec2<Scalar> e = uk - ref.inputs.col(k);
      const Vec2<Scalar> du = uk - last;
      j += p_.step * rw.dot(e.cwiseAbs2()) + ra.dot(du.cwiseAbs2());
      g.template segment<2>(2 * k) += Scalar(2) * p_.step * rw.cwiseProduct(e) + Scalar(2) * ra.cwiseProduct(du);
      if (k > 0) g.template segment<2>(2 * (k - 1)) -= Scalar(2) * ra.cwiseProduct(du);
      last = uk;
    }
    return j;
  }

  /// The plan: u_k in column k (after solve(): the solution).
  const Inputs& inputs() const noexcept { return u_; }
  /// Replace the plan (a warm start from elsewhere, or a test's point). Real-time safe.
  void set_inputs(const Inputs& u) noexcept {
    u_ = u;
    warm_ = false;
  }
  /// The command to apply, u_0.
  Vec2<Scalar> command() const noexcept { return u_.col(0); }
  /// The predicted states q_1 … q_N of the plan (after solve() or linearize()).
  const States& states() const noexcept { return states_; }
  /// The gradient of the cost over U from the last linearize().
  const Vector& gradient() const noexcept { return qp_data_.gradient; }
  /// The Gauss–Newton Hessian from the last linearize().
  const Hessian& hessian() const noexcept { return qp_data_.hessian; }
  /// The last QP (the Hessian, the gradient and the bounds on ΔU) and its solver.
  const DifferenceBoundQp<Scalar, kVariables>& qp() const noexcept { return qp_data_; }
  /// The QP solver of the last SQP step (its solution ΔU and multipliers).
  const InteriorPointQp<Scalar, kVariables>& qp_solver() const noexcept { return qp_; }
  /// The parameters it was built with.
  const NmpcParams<Scalar>& params() const noexcept { return p_; }

 private:
  // R: the constant Hessian of the input terms (channel by channel, lag 2).
  void input_hessian() noexcept {
    input_hessian_.setZero();
    const Scalar rw[2] = {p_.speed_weight, p_.turn_rate_weight};
    const Scalar ra[2] = {p_.acceleration_weight / p_.step, p_.angular_acceleration_weight / p_.step};
    for (int k = 0; k < N; ++k)
      for (int c = 0; c < 2; ++c) {
        const int i = 2 * k + c;
        input_hessian_(i, i) += Scalar(2) * p_.step * rw[c] + Scalar(2) * ra[c];
        if (k + 1 < N) {
          input_hessian_(i, i) += Scalar(2) * ra[c];
          input_hessian_(i, i + 2) -= Scalar(2) * ra[c];
          input_hessian_(i + 2, i) -= Scalar(2) * ra[c];
        }
      }
  }

  Vec2<Scalar> box() const noexcept { return Vec2<Scalar>(p_.limits.v_max, p_.limits.omega_max); }
  Vec2<Scalar> rate() const noexcept { return Vec2<Scalar>(p_.limits.accel_max, p_.limits.alpha_max) * p_.step; }
  Vec2<Scalar> clamp_to_box(const Vec2<Scalar>& u) const noexcept { return u.cwiseMax(-box()).cwiseMin(box()); }

  // The QP's bounds on ΔU: the box and the rates, moved by the current plan; u_0's rate from u_−1 into its box.
  void bounds(const Vec2<Scalar>& prev) noexcept {
    const Vec2<Scalar> b = box(), r = rate();
    qp_data_.lag = 2;
    for (int k = 0; k < N; ++k) {
      const Vec2<Scalar> uk = u_.col(k);
      Vec2<Scalar> lo = -b, hi = b;
      if (k == 0) {
        lo = lo.cwiseMax(prev - r);
        hi = hi.cwiseMin(prev + r);
      } else {
        const Vec2<Scalar> d = uk - u_.col(k - 1);
        qp_data_.diff_lower.template segment<2>(2 * k) = -r - d;
        qp_data_.diff_upper.template segment<2>(2 * k) = r - d;
      }
      qp_data_.lower.template segment<2>(2 * k) = lo - uk;
      qp_data_.upper.template segment<2>(2 * k) = hi - uk;
    }
  }

  // The interior point meets the bounds to its tolerance: clip the plan onto them exactly, stage by stage
  // from u_−1 (inside the box, so each stage's interval is never empty).
  void clip_to_constraints(const Vec2<Scalar>& prev) noexcept {
    const Vec2<Scalar> b = box(), r = rate();
    Vec2<Scalar> last = prev;
    for (int k = 0; k < N; ++k) {
      const Vec2<Scalar> lo = (-b).cwiseMax(last - r), hi = b.cwiseMin(last + r);
      u_.col(k) = u_.col(k).cwiseMax(lo).cwiseMin(hi);
      last = u_.col(k);
    }
  }

  void predict(const Vec3<Scalar>& q0) noexcept {
    Vec3<Scalar> q = q0, next;
    for (int k = 0; k < N; ++k) {
      unicycle_rk4_step(q, Vec2<Scalar>(u_.col(k)), p_.step, next);
      q = next;
      states_.col(k) = q;
    }
  }

  NmpcParams<Scalar> p_;
  Scalar tolerance_ = Scalar(1e-6);
  bool warm_ = false;
  Inputs u_ = Inputs::Zero();
  States states_ = States::Zero();
  Eigen::Matrix<Scalar, 3, kVariables> sens_ = Eigen::Matrix<Scalar, 3, kVariables>::Zero();
  Eigen::Matrix<Scalar, 3 * N, kVariables> jac_ = Eigen::Matrix<Scalar, 3 * N, kVariables>::Zero();
  Hessian input_hessian_ = Hessian::Zero();
  DifferenceBoundQp<Scalar, kVariables> qp_data_;
  InteriorPointQp<Scalar, kVariables> qp_;
};

/// The real-time NMPC as a control-period step (NmpcRtiPlanner::step): a
/// solve every h from the measured pose, the trajectory sampled over the
/// horizon, and the plan's first input held in between, as the Python
/// reference's driver does (bindings/python/backstep/nmpc.py).
template <class Scalar, int N>
class NmpcRtiPlanner {
 public:
  /// Validates p (throws InvalidParameter naming the key, the value and what was expected).
  explicit NmpcRtiPlanner(const NmpcParams<Scalar>& p) : solver_(p) {}

  /// Start over from `last_command` (e.g. the measured velocity): the next step solves cold. Real-time safe.
  void reset(const Vec2<Scalar>& last_command = Vec2<Scalar>::Zero()) noexcept {
    solver_.reset();
    last_ = all_finite(last_command) ? last_command : Vec2<Scalar>::Zero();
    until_solve_ = Scalar(0);
    info_ = NmpcSolveInfo<Scalar>{};
  }

  /// One control period of length dt at time t from the measured pose:
  /// a new solve when h has passed since the last one (the first step after
  /// reset() solves), the command [v_c, ω_c] into `command`. Returns
  /// Status::command_held when the solve failed (the last command again),
  /// fault_invalid_dt or fault_invalid_input (the last valid command, the
  /// state unchanged) on a bad dt, pose, t or reference sample; never a
  /// non-finite command. Real-time safe.
  Status step(const Trajectory<Scalar>& trajectory, Scalar t, const Vec3<Scalar>& pose, Scalar dt,
              Vec2<Scalar>& command) noexcept {
    command = last_;
    if (!valid_dt(dt)) return Status::fault_invalid_dt;
    if (!all_finite(pose) || !is_finite(t)) return Status::fault_invalid_input;
    const Scalar h = solver_.params().step;
    Status s = held_ ? Status::command_held : Status::ok;
    if (until_solve_ <= Scalar(1e-3) * h) {
      for (int k = 0; k < N; ++k) {
        const ReferenceSample<Scalar> in = trajectory.sample(t + Scalar(k) * h);
        ref_.inputs.col(k) << in.v, in.omega;
        ref_.poses.col(k) = trajectory.sample(t + Scalar(k + 1) * h).pose;
      }
      info_ = solver_.solve(pose, ref_, last_);
      if (info_.status == NmpcSolveStatus::invalid_input) return Status::fault_invalid_input;
      held_ = !info_.usable();
      if (held_) {
        s = Status::command_held;
      } else {
        last_ = solver_.command();
        s = Status::ok;
      }
      until_solve_ = std::max(until_solve_ + h, Scalar(0));
      solves_ += 1;
    }
    until_solve_ -= dt;
    command = last_;
    return s;
  }

  /// The command the steps put out (the last usable plan's first input, or reset()'s).
  const Vec2<Scalar>& command() const noexcept { return last_; }
  /// What the last solve did.
  const NmpcSolveInfo<Scalar>& last_solve() const noexcept { return info_; }
  /// The number of solves since construction.
  long solves() const noexcept { return solves_; }
  /// The horizon's reference of the last solve.
  const NmpcReference<Scalar, N>& reference() const noexcept { return ref_; }
  /// The solver (its plan, predicted states and QP).
  const NmpcRti<Scalar, N>& solver() const noexcept { return solver_; }

 private:
  NmpcRti<Scalar, N> solver_;
  NmpcReference<Scalar, N> ref_;
  NmpcSolveInfo<Scalar> info_;
  Vec2<Scalar> last_ = Vec2<Scalar>::Zero();
  Scalar until_solve_ = Scalar(0);
  bool held_ = false;
  long solves_ = 0;
};

}  // namespace backstep
