#include "test_support.hpp"

#include "backstep/kinematics.hpp"
#include "backstep/rk4.hpp"

namespace backstep {
namespace {

template <class Scalar>
class Kinematics : public ::testing::Test {};
TYPED_TEST_SUITE(Kinematics, test::Scalars);

TYPED_TEST(Kinematics, ForwardInverseRoundTrip) {
  using S = TypeParam;
  test::Rng rng(1);
  const WheelGeometry<S> g{S(0.095), S(0.24)};
  for (int i = 0; i < 1000; ++i) {
    const Vec2<S> nu(S(rng.uniform(-2, 2)), S(rng.uniform(-5, 5)));
    const Vec2<S> back = wheel_to_body(g, body_to_wheel(g, nu));
    EXPECT_NEAR(back[0], nu[0], 1e3 * test::roundoff<S>() * (1 + std::abs(nu[0])));
    EXPECT_NEAR(back[1], nu[1], 1e3 * test::roundoff<S>() * (1 + std::abs(nu[1])));
    const Vec2<S> w(S(rng.uniform(-20, 20)), S(rng.uniform(-20, 20)));
    EXPECT_TRUE(body_to_wheel(g, wheel_to_body(g, w)).isApprox(w, S(10 * test::roundoff<S>())));
  }
}

TYPED_TEST(Kinematics, WheelSpeedsGiveTheRightMotion) {
  using S = TypeParam;
  const WheelGeometry<S> g{S(0.1), S(0.25)};
  // Equal wheels: straight at R φ̇; opposite wheels: turn in place at R φ̇ / L.
  EXPECT_NEAR(wheel_to_body(g, Vec2<S>(S(2), S(2)))[0], S(0.2), 1e-6);
  EXPECT_NEAR(wheel_to_body(g, Vec2<S>(S(2), S(2)))[1], S(0), 1e-6);
  EXPECT_NEAR(wheel_to_body(g, Vec2<S>(S(1), S(-1)))[1], S(0.4), 1e-6);  // right forward: ccw
}

TYPED_TEST(Kinematics, ArcOdometryMatchesFineIntegration) {
  using S = TypeParam;
  test::Rng rng(2);
  for (int i = 0; i < 200; ++i) {
    const Vec3<S> pose(S(rng.uniform(-3, 3)), S(rng.uniform(-3, 3)), S(rng.uniform(-3, 3)));
    Vec2<S> nu(S(rng.uniform(-1.5, 1.5)), S(rng.uniform(-4, 4)));
    if (i % 10 == 0) nu[1] = S(1e-9);  // the straight-line branch
    const S dt = S(rng.uniform(0.001, 0.5));
    const Vec3<S> arc = integrate_arc(pose, nu, dt);
    const auto f = [&](S, const Vec3<S>& q) { return pose_rate(q, nu); };
    Vec3<S> fine = rk4_integrate(f, S(0), pose, dt, 200);
    fine[2] = wrap_angle(fine[2]);
    const double tol = std::is_same<S, double>::value ? 1e-11 : 2e-5;
    EXPECT_NEAR(arc[0], fine[0], tol * 10) << i;
    EXPECT_NEAR(arc[1], fine[1], tol * 10) << i;
    EXPECT_NEAR(wrap_angle(S(arc[2] - fine[2])), S(0), tol * 10) << i;
  }
}

TYPED_TEST(Kinematics, WrapAngleIsInHalfOpenInterval) {
  using S = TypeParam;
  const S pi = S(EIGEN_PI);
  EXPECT_EQ(wrap_angle(pi), pi);
  EXPECT_NEAR(wrap_angle(-pi), pi, 1e-6);
  EXPECT_NEAR(wrap_angle(S(3) * pi + S(0.1)), -pi + S(0.1), 1e-5);
  test::Rng rng(3);
  for (int i = 0; i < 1000; ++i) {
    const S a = S(rng.uniform(-100, 100));
    const S w = wrap_angle(a);
    EXPECT_GT(w, -pi);
    EXPECT_LE(w, pi);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e3 * test::roundoff<S>() * 100);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e3 * test::roundoff<S>() * 100);
  }
}

TYPED_TEST(Kinematics, TrackingErrorIsTheReferenceInTheRobotFrame) {
  using S = TypeParam;
  // Robot at the origin facing +y: a reference 1 m ahead along +y is e_x = 1.
  const Vec3<S> e = tracking_error(Vec3<S>(S(0), S(1), S(EIGEN_PI / 2)), Vec3<S>(S(0), S(0), S(EIGEN_PI / 2)));
  EXPECT_NEAR(e[0], 1, 1e-6);
  EXPECT_NEAR(e[1], 0, 1e-6);
  EXPECT_NEAR(e[2], 0, 1e-6);
  // T_e is the matrix form of the same thing.
  const Vec3<S> q(S(0.3), S(-0.2), S(2.9)), qr(S(1), S(2), S(-3));
  Vec3<S> diff = qr - q;
  const Vec3<S> via_matrix = world_to_robot(q[2]) * diff;
  const Vec3<S> direct = tracking_error(qr, q);
  EXPECT_NEAR(direct[0], via_matrix[0], 1e-5);
  EXPECT_NEAR(direct[1], via_matrix[1], 1e-5);
  EXPECT_NEAR(direct[2], wrap_angle(via_matrix[2]), 1e-5);
}

}  // namespace
}  // namespace backstep
