#include "test_support.hpp"

#include "backstep/rk4.hpp"
#include "backstep/unicycle_rk4.hpp"

namespace backstep {
namespace {

template <class Scalar>
class UnicycleRk4 : public ::testing::Test {};
TYPED_TEST_SUITE(UnicycleRk4, test::Scalars);

// States and inputs over the whole range the NMPC sees: hω/2 on both sides of sin_cos's
// series thresholds (1e-3 and 0.1), reversing, headings beyond ±π.
template <class Scalar>
void random_point(test::Rng& rng, Vec3<Scalar>& q, Vec2<Scalar>& u, int i) {
  q << Scalar(rng.uniform(-3, 3)), Scalar(rng.uniform(-3, 3)), Scalar(rng.uniform(-7, 7));
  const double omega_scale[] = {1e-4, 1e-2, 1, 10};
  u << Scalar(rng.uniform(-1.5, 1.5)), Scalar(rng.uniform(-1, 1) * omega_scale[i % 4]);
}

// The step is the RK4 of f(q, u) = [v cos θ, v sin θ, ω] that nmpc.py builds in CasADi (rk4.hpp's
// generic step of the same f), to rounding.
TYPED_TEST(UnicycleRk4, IsTheRk4StepOfTheUnicycle) {
  using S = TypeParam;
  test::Rng rng(31);
  for (int i = 0; i < 400; ++i) {
    Vec3<S> q, next;
    Vec2<S> u;
    random_point(rng, q, u, i);
    const S h = S(0.05);
    unicycle_rk4_step(q, u, h, next);
    const auto f = [&](S, const Vec3<S>& x) { return Vec3<S>(u[0] * std::cos(x[2]), u[0] * std::sin(x[2]), u[1]); };
    const Vec3<S> expected = rk4_step(f, S(0), q, h);
    EXPECT_LE((next - expected).template lpNorm<Eigen::Infinity>(), S(16) * std::numeric_limits<S>::epsilon() * (S(1) + q.template lpNorm<Eigen::Infinity>()))
        << i << ": " << next.transpose() << " vs " << expected.transpose();
  }
}

// A = ∂q⁺/∂q and B = ∂q⁺/∂u against central finite differences of the step itself, column by
// column; the Jacobians do not change the state the step writes.
TYPED_TEST(UnicycleRk4, JacobiansMatchCentralDifferences) {
  using S = TypeParam;
  // Central differences: truncation O(δ²), rounding O(ε/δ); δ = ε^(1/3) balances them.
  const S delta = std::cbrt(std::numeric_limits<S>::epsilon()) * S(4);
  const S tol = std::is_same<S, double>::value ? S(1e-8) : S(2e-4);
  test::Rng rng(7);
  for (int i = 0; i < 400; ++i) {
    Vec3<S> q, next, plain;
    Vec2<S> u;
    random_point(rng, q, u, i);
    const S h = S(0.05);
    Mat3<S> A;
    Mat32<S> B;
    unicycle_rk4_step(q, u, h, next, &A, &B);
    unicycle_rk4_step(q, u, h, plain);
    EXPECT_EQ(next, plain);
    for (int c = 0; c < 3; ++c) {
      Vec3<S> qp = q, qm = q, np, nm;
      qp[c] += delta;
      qm[c] -= delta;
      unicycle_rk4_step(qp, u, h, np);
      unicycle_rk4_step(qm, u, h, nm);
      const Vec3<S> fd = (np - nm) / (qp[c] - qm[c]);
      EXPECT_LE((A.col(c) - fd).template lpNorm<Eigen::Infinity>(), tol) << i << " A col " << c << "\n" << A;
    }
    for (int c = 0; c < 2; ++c) {
      Vec2<S> up = u, um = u;
      Vec3<S> np, nm;
      up[c] += delta;
      um[c] -= delta;
      unicycle_rk4_step(q, up, h, np);
      unicycle_rk4_step(q, um, h, nm);
      const Vec3<S> fd = (np - nm) / (up[c] - um[c]);
      EXPECT_LE((B.col(c) - fd).template lpNorm<Eigen::Infinity>(), tol) << i << " B col " << c << "\n" << B;
    }
  }
}

// In float the Jacobians are the double ones to float rounding (the differences above cannot be
// finer than about 1e-4 in float).
TEST(UnicycleRk4Float, JacobiansAreTheDoubleOnesRounded) {
  test::Rng rng(11);
  for (int i = 0; i < 400; ++i) {
    Vec3<float> q, next;
    Vec2<float> u;
    random_point(rng, q, u, i);
    Mat3<float> A;
    Mat32<float> B;
    unicycle_rk4_step(q, u, 0.05f, next, &A, &B);
    Vec3<double> next_d;
    Mat3<double> A_d;
    Mat32<double> B_d;
    unicycle_rk4_step(Vec3<double>(q.cast<double>()), Vec2<double>(u.cast<double>()), 0.05, next_d, &A_d, &B_d);
    const double tol = 32 * std::numeric_limits<float>::epsilon();
    EXPECT_LE((A.cast<double>() - A_d).lpNorm<Eigen::Infinity>(), tol * (1 + A_d.lpNorm<Eigen::Infinity>())) << i;
    EXPECT_LE((B.cast<double>() - B_d).lpNorm<Eigen::Infinity>(), tol * (1 + B_d.lpNorm<Eigen::Infinity>())) << i;
  }
}

// Only one Jacobian asked for: the other pointer is left alone, the one asked for is the same.
TYPED_TEST(UnicycleRk4, EitherJacobianAlone) {
  using S = TypeParam;
  const Vec3<S> q(S(0.3), S(-0.2), S(1.1));
  const Vec2<S> u(S(0.8), S(-2));
  Vec3<S> next;
  Mat3<S> A, A_only;
  Mat32<S> B, B_only;
  unicycle_rk4_step(q, u, S(0.05), next, &A, &B);
  unicycle_rk4_step(q, u, S(0.05), next, &A_only, static_cast<Mat32<S>*>(nullptr));
  unicycle_rk4_step(q, u, S(0.05), next, static_cast<Mat3<S>*>(nullptr), &B_only);
  EXPECT_EQ(A, A_only);
  EXPECT_EQ(B, B_only);
}

}  // namespace
}  // namespace backstep
