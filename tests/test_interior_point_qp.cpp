#include "test_support.hpp"

#include "backstep/interior_point_qp.hpp"

namespace backstep {
namespace {

template <class Scalar>
class InteriorPointQpTest : public ::testing::Test {};
TYPED_TEST_SUITE(InteriorPointQpTest, test::Scalars);

constexpr double kInf = std::numeric_limits<double>::infinity();

// A random strictly convex QP with box bounds and difference bounds at `lag`, some of them absent
// (±∞) and some one-sided, all containing 0 so that it is feasible; the unconstrained minimiser is
// pushed out of the box so that bounds are active.
template <class Scalar, int n>
DifferenceBoundQp<Scalar, n> random_qp(test::Rng& rng, int lag) {
  DifferenceBoundQp<Scalar, n> qp;
  Eigen::Matrix<double, n, n> m;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m(i, j) = rng.uniform(-1, 1);
  const Eigen::Matrix<double, n, n> h = m.transpose() * m + 0.1 * Eigen::Matrix<double, n, n>::Identity();
  qp.hessian = h.template cast<Scalar>();
  qp.lag = lag;
  for (int j = 0; j < n; ++j) {
    qp.gradient[j] = Scalar(rng.uniform(-5, 5));
    const double kind = rng.uniform(0, 1);
    qp.lower[j] = Scalar(kind < 0.15 ? -kInf : -rng.uniform(0.05, 1));
    qp.upper[j] = Scalar(kind > 0.85 ? kInf : rng.uniform(0.05, 1));
    const double dkind = rng.uniform(0, 1);
    qp.diff_lower[j] = Scalar(dkind < 0.2 ? -kInf : -rng.uniform(0.02, 0.5));
    qp.diff_upper[j] = Scalar(dkind > 0.8 ? kInf : rng.uniform(0.02, 0.5));
  }
  return qp;
}

// The KKT conditions of the QP at (x, z), checked from outside the solver: stationarity
// H x + g = Cᵀ z, z ≥ 0, the rows met (to tol), and complementarity z_i (c_iᵀ x − b_i) ≈ 0
// for each row; absent rows have z = 0.
template <class Scalar, int n>
void expect_kkt(const DifferenceBoundQp<Scalar, n>& qp, const Eigen::Matrix<Scalar, n, 1>& xs,
                const Eigen::Array<Scalar, n, 4>& zs, double tol, const std::string& what) {
  const Eigen::Matrix<double, n, 1> x = xs.template cast<double>();
  const Eigen::Array<double, n, 4> z = zs.template cast<double>();
  Eigen::Matrix<double, n, 1> ctz = (z.col(0) - z.col(1)).matrix();
  for (int j = qp.lag; j < n; ++j) {
    ctz[j] += z(j, 2) - z(j, 3);
    ctz[j - qp.lag] -= z(j, 2) - z(j, 3);
  }
  const Eigen::Matrix<double, n, 1> stationarity =
      qp.hessian.template cast<double>() * x + qp.gradient.template cast<double>() - ctz;
  const double scale = 1 + qp.gradient.template cast<double>().template lpNorm<Eigen::Infinity>();
  EXPECT_LE(stationarity.template lpNorm<Eigen::Infinity>(), tol * scale) << what;
  EXPECT_GE(z.minCoeff(), 0.0) << what;
  for (int j = 0; j < n; ++j) {
    const double d = j >= qp.lag ? x[j] - x[j - qp.lag] : 0;
    const double rows[4] = {x[j] - double(qp.lower[j]), double(qp.upper[j]) - x[j], d - double(qp.diff_lower[j]),
                            double(qp.diff_upper[j]) - d};
    for (int c = 0; c < 4; ++c) {
      const bool present = std::isfinite(rows[c]) && (c < 2 || j >= qp.lag);
      if (!present) {
        EXPECT_EQ(z(j, c), 0.0) << what << " row " << j << " kind " << c;
        continue;
      }
      EXPECT_GE(rows[c], -tol) << what << " row " << j << " kind " << c;
      EXPECT_LE(z(j, c) * rows[c], tol * scale) << what << " row " << j << " kind " << c;
    }
  }
}

TYPED_TEST(InteriorPointQpTest, RandomProblemsMeetTheKktConditions) {
  using S = TypeParam;
  const double tol = std::is_same<S, double>::value ? 1e-7 : 2e-3;
  const S solver_tol = std::is_same<S, double>::value ? S(1e-9) : S(1e-4);
  test::Rng rng(2026);
  InteriorPointQp<S, 8> small;
  InteriorPointQp<S, 40> nmpc_sized;
  int active = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int lag = 1 + trial % 2;
    {
      const auto qp = random_qp<S, 8>(rng, lag);
      const QpResult<S> r = small.solve(qp, 50, solver_tol);
      ASSERT_EQ(r.status, QpStatus::converged) << trial << " after " << r.iterations << ": dual " << r.dual_residual
                                               << ", primal " << r.primal_residual << ", mu " << r.complementarity;
      EXPECT_LE(r.iterations, 50);
      expect_kkt(qp, small.x(), small.multipliers(), tol, "n = 8, trial " + std::to_string(trial));
      active += (small.multipliers() > S(1e-3)).count();
    }
    {
      const auto qp = random_qp<S, 40>(rng, lag);
      const QpResult<S> r = nmpc_sized.solve(qp, 50, solver_tol);
      ASSERT_EQ(r.status, QpStatus::converged) << trial << " after " << r.iterations << ": dual " << r.dual_residual
                                               << ", primal " << r.primal_residual << ", mu " << r.complementarity;
      expect_kkt(qp, nmpc_sized.x(), nmpc_sized.multipliers(), tol, "n = 40, trial " + std::to_string(trial));
    }
  }
  EXPECT_GT(active, 60);  // the bounds were active, not only the unconstrained minimum
}

// No bound active: the solution is −H⁻¹ g.
TYPED_TEST(InteriorPointQpTest, InactiveBoundsGiveTheUnconstrainedMinimum) {
  using S = TypeParam;
  test::Rng rng(5);
  auto qp = random_qp<S, 8>(rng, 2);
  qp.gradient *= S(0.001);
  qp.lower.setConstant(S(-100));
  qp.upper.setConstant(S(100));
  qp.diff_lower.setConstant(-std::numeric_limits<S>::infinity());
  qp.diff_upper.setConstant(S(100));
  InteriorPointQp<S, 8> solver;
  const QpResult<S> r = solver.solve(qp, 50, S(std::is_same<S, double>::value ? 1e-12 : 1e-5));
  ASSERT_EQ(r.status, QpStatus::converged);
  const Eigen::Matrix<double, 8, 1> exact =
      -qp.hessian.template cast<double>().llt().solve(qp.gradient.template cast<double>());
  const double tol = std::is_same<S, double>::value ? 1e-9 : 1e-4;
  EXPECT_LE((solver.x().template cast<double>() - exact).template lpNorm<Eigen::Infinity>(),
            tol * (1 + exact.template lpNorm<Eigen::Infinity>()));
}

// By hand: min ½ (x_0² + x_1²) − 2 x_0 s.t. x_0 ≤ 1, x_1 ≤ 0.5, x_1 − x_0 ≤ 0.25 → x = (1, 0), and
// only x_0 ≤ 1 active, with multiplier 1.
TYPED_TEST(InteriorPointQpTest, AKnownActiveBound) {
  using S = TypeParam;
  DifferenceBoundQp<S, 2> qp;
  qp.gradient << S(-2), S(0);
  qp.upper << S(1), S(0.5);
  qp.diff_upper << S(0), S(0.25);  // entry 0 is below the lag: no row
  qp.lag = 1;
  InteriorPointQp<S, 2> solver;
  const QpResult<S> r = solver.solve(qp, 30, S(1e-6));
  ASSERT_EQ(r.status, QpStatus::converged);
  EXPECT_NEAR(double(solver.x()[0]), 1.0, 1e-5);
  EXPECT_NEAR(double(solver.x()[1]), 0.0, 1e-5);
  EXPECT_NEAR(double(solver.multipliers()(0, 1)), 1.0, 1e-4);  // the row −x_0 ≥ −1
  EXPECT_NEAR(double(solver.multipliers()(1, 1)), 0.0, 1e-4);
}

// The iteration bound is a hard bound: at most max_iterations, then iteration_limit with a finite
// iterate; 0 iterations is the starting point.
TYPED_TEST(InteriorPointQpTest, TheIterationBoundGivesAStatus) {
  using S = TypeParam;
  test::Rng rng(9);
  const auto qp = random_qp<S, 40>(rng, 2);
  InteriorPointQp<S, 40> solver;
  const QpResult<S> full = solver.solve(qp, 100, S(1e-5));
  ASSERT_EQ(full.status, QpStatus::converged);
  ASSERT_GT(full.iterations, 3);
  for (int bound : {0, 1, 3, full.iterations - 1}) {
    const QpResult<S> r = solver.solve(qp, bound, S(1e-5));
    EXPECT_EQ(r.status, QpStatus::iteration_limit) << bound;
    EXPECT_EQ(r.iterations, bound);
    EXPECT_TRUE(all_finite(solver.x())) << bound;
  }
  EXPECT_EQ(solver.solve(qp, full.iterations, S(1e-5)).status, QpStatus::converged);
}

// An infeasible problem (l > u) never claims convergence and stops at its bound, x finite.
TYPED_TEST(InteriorPointQpTest, AnInfeasibleProblemStopsAtTheBound) {
  using S = TypeParam;
  DifferenceBoundQp<S, 4> qp;
  qp.lower[2] = S(1);
  qp.upper[2] = S(0.5);
  InteriorPointQp<S, 4> solver;
  const QpResult<S> r = solver.solve(qp, 40, S(1e-6));
  EXPECT_NE(r.status, QpStatus::converged);
  EXPECT_LE(r.iterations, 40);
  EXPECT_TRUE(all_finite(solver.x()));
}

TYPED_TEST(InteriorPointQpTest, BadDataGivesAStatusAndAFiniteX) {
  using S = TypeParam;
  InteriorPointQp<S, 4> solver;
  DifferenceBoundQp<S, 4> qp;
  qp.gradient[1] = std::numeric_limits<S>::quiet_NaN();
  QpResult<S> r = solver.solve(qp, 30, S(1e-6));
  EXPECT_EQ(r.status, QpStatus::not_finite);
  EXPECT_TRUE(solver.x().isZero());
  qp.gradient[1] = S(0);
  qp.upper[3] = std::numeric_limits<S>::quiet_NaN();
  EXPECT_EQ(solver.solve(qp, 30, S(1e-6)).status, QpStatus::not_finite);
  qp.upper[3] = S(1);
  qp.hessian(2, 2) = S(-1);  // not convex
  r = solver.solve(qp, 30, S(1e-6));
  EXPECT_EQ(r.status, QpStatus::not_convex);
  EXPECT_TRUE(all_finite(solver.x()));
}

TYPED_TEST(InteriorPointQpTest, ASolveAllocatesNothing) {
  using S = TypeParam;
  test::Rng rng(3);
  const auto qp = random_qp<S, 40>(rng, 2);
  InteriorPointQp<S, 40> solver;
  test::NoAllocationScope guard;
  const QpResult<S> r = solver.solve(qp, 50, S(1e-5));
  EXPECT_EQ(guard.allocations(), 0);
  EXPECT_EQ(r.status, QpStatus::converged);
}

}  // namespace
}  // namespace backstep
