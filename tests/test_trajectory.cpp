#include "test_support.hpp"

#include <memory>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

// v_r, ω_r, θ_r and their rates must agree with finite differences of the
// sampled pose: the analytic expressions are derivatives.
void expect_consistent(const Trajectory<double>& tr, double t0, double t1, bool check_rates = true) {
  const double h = 1e-5;
  for (double t = t0; t < t1; t += 0.37) {
    const auto a = tr.sample(t - h), b = tr.sample(t + h), r = tr.sample(t);
    const double dx = (b.pose[0] - a.pose[0]) / (2 * h), dy = (b.pose[1] - a.pose[1]) / (2 * h);
    EXPECT_NEAR(std::hypot(dx, dy), r.v, 1e-6) << t;
    if (r.v > 1e-9) {
      EXPECT_NEAR(wrap_angle(std::atan2(dy, dx) - r.pose[2]), 0, 1e-6) << t;
    }
    EXPECT_NEAR(wrap_angle(b.pose[2] - a.pose[2]) / (2 * h), r.omega, 1e-5) << t;
    if (check_rates) {
      EXPECT_NEAR((b.v - a.v) / (2 * h), r.v_dot, 1e-5) << t;
      EXPECT_NEAR((b.omega - a.omega) / (2 * h), r.omega_dot, 1e-4) << t;
    }
  }
}

TEST(Trajectory, PaperShapesHaveAnalyticDerivatives) {
  expect_consistent(LinearTrajectory<double>(), 0, 20);
  expect_consistent(SinusoidalTrajectory<double>(), 0, 30);
  expect_consistent(CircularTrajectory<double>(), 0, 40);
}

TEST(Trajectory, PaperDefaultsMatchMathMd) {
  const CircularTrajectory<double> c;
  EXPECT_NEAR(c.sample(0).pose[0], 0, 1e-12);
  EXPECT_NEAR(c.sample(0).pose[1], -1.5, 1e-12);
  EXPECT_NEAR(c.sample(0).pose[2], 0, 1e-12);  // counter-clockwise from the bottom: heading +x
  EXPECT_NEAR(c.sample(0).omega, 0.5 / 1.5, 1e-12);
  const double period = 2 * EIGEN_PI * 1.5 / 0.5;
  EXPECT_NEAR((c.sample(period).pose.head<2>() - c.sample(0).pose.head<2>()).norm(), 0, 1e-9);
  const LinearTrajectory<double> l;
  EXPECT_NEAR(l.sample(2).pose[0], std::cos(EIGEN_PI / 4), 1e-12);
  EXPECT_NEAR(l.sample(2).pose[1], std::sin(EIGEN_PI / 4), 1e-12);
  const SinusoidalTrajectory<double> s;
  EXPECT_NEAR(s.sample(3).pose[0], 1.5, 1e-12);
  EXPECT_NEAR(s.sample(3).pose[1], std::sin(1.5), 1e-12);
}

TEST(Trajectory, RectangleVisitsItsCornersOnTime) {
  TrajectoryConfig cfg;
  cfg.type = TrajectoryConfig::Type::rectangular;
  const auto tr = make_trajectory<double>(cfg);
  const double corners[5][3] = {{0, 0, 0}, {8, 4, 0}, {14, 4, 3}, {22, 0, 3}, {28, 0, 0}};
  for (const auto& c : corners) {
    EXPECT_NEAR(tr->sample(c[0]).pose[0], c[1], 1e-12);
    EXPECT_NEAR(tr->sample(c[0]).pose[1], c[2], 1e-12);
  }
  EXPECT_NEAR(tr->sample(4).pose[2], 0, 1e-12);
  EXPECT_NEAR(tr->sample(11).pose[2], EIGEN_PI / 2, 1e-12);
  EXPECT_NEAR(tr->sample(18).pose[2], EIGEN_PI, 1e-12);
  EXPECT_NEAR(tr->sample(25).pose[2], -EIGEN_PI / 2, 1e-12);
  EXPECT_NEAR(tr->sample(25).v, 0.5, 1e-12);
  EXPECT_EQ(tr->sample(25).omega, 0);
  expect_consistent(*tr, 0.1, 7.9, false);
  EXPECT_EQ(tr->sample(40).v, 0);  // rests at the end
}

TEST(Trajectory, CubicWaypointsPassThroughTheirPointsSmoothly) {
  std::vector<Waypoint<double>> w = {{0, 0, 0}, {2, 1, 0.5}, {4, 2, 0}, {7, 2, -1}, {9, 0, -1}};
  const WaypointTrajectory<double> tr(w, WaypointTrajectory<double>::Interpolation::cubic);
  for (const auto& p : w) {
    EXPECT_NEAR(tr.sample(p.t).pose[0], p.x, 1e-12);
    EXPECT_NEAR(tr.sample(p.t).pose[1], p.y, 1e-12);
  }
  expect_consistent(tr, 0.05, 8.9);
  // C¹: velocity continuous across a knot.
  const auto a = tr.sample(4 - 1e-9), b = tr.sample(4 + 1e-9);
  EXPECT_NEAR(a.v, b.v, 1e-6);
  EXPECT_NEAR(wrap_angle(a.pose[2] - b.pose[2]), 0, 1e-6);
}

TEST(Trajectory, WaypointValidation) {
  using W = WaypointTrajectory<double>;
  EXPECT_THROW(W({{0, 0, 0}}, W::Interpolation::linear), InvalidParameter);
  try {
    W({{0, 0, 0}, {1, 1, 1}, {1, 2, 2}}, W::Interpolation::cubic);
    FAIL();
  } catch (const InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("strictly increasing"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CircularTrajectory<double>(Vec2<double>::Zero(), -1.0), InvalidParameter);
}

}  // namespace
}  // namespace backstep
