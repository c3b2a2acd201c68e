// A cubic waypoint path with motion auto comes to rest at each cusp and
// turns round there: the reference heading must be continuous through the
// cusp whatever the angle between the legs (issue 28: 0.46 rad jumps on a
// cusp that was not a straight reversal, 0.81 rad on the three-point turn).
// Bounds from the claim: sampled every 1e-4 s, the heading moves by no more
// than the largest |omega_r| of the path allows, and the path still passes
// through every waypoint at its time, at rest at the cusps.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "backstep/trajectory.hpp"

namespace backstep {
namespace {

using Points = std::vector<Waypoint<double>>;

struct HeadingWalk {
  double worst_step = 0;   // largest |wrapped change| of theta_r between samples [rad]
  double worst_omega = 0;  // largest |omega_r| [rad/s]
  bool finite = true;
};

HeadingWalk walk(const WaypointTrajectory<double>& traj, double dt) {
  HeadingWalk w;
  double last = traj.sample(traj.start_time()).pose[2];
  for (double t = traj.start_time() + dt; t <= traj.end_time() + 0.5; t += dt) {
    const ReferenceSample<double> r = traj.sample(t);
    w.finite = w.finite && std::isfinite(r.pose[2]) && std::isfinite(r.omega) && std::isfinite(r.v);
    w.worst_step = std::max(w.worst_step, std::abs(wrap_angle(r.pose[2] - last)));
    w.worst_omega = std::max(w.worst_omega, std::abs(r.omega));
    last = r.pose[2];
  }
  return w;
}

void expect_continuous_through_cusps(const Points& pts, const char* what) {
  const WaypointTrajectory<double> traj(pts, WaypointTrajectory<double>::Interpolation::cubic, Motion::autodetect);
  const double dt = 1e-4;
  const HeadingWalk w = walk(traj, dt);
  ASSERT_TRUE(w.finite) << what;
  // A continuous heading moves by at most max|omega_r| dt a sample (with a margin for omega_r's change
  // within a sample); a jump of even 0.05 rad fails it.
  EXPECT_LT(w.worst_step, 1.5 * w.worst_omega * dt + 1e-9) << what << ": max |omega_r| " << w.worst_omega;
  EXPECT_LT(w.worst_step, 0.01) << what;
  for (std::size_t i = 0; i < pts.size(); ++i) {  // the waypoints themselves are kept
    const ReferenceSample<double> r = traj.sample(pts[i].t);
    EXPECT_NEAR(r.pose[0], pts[i].x, 1e-12) << what << " waypoint " << i;
    EXPECT_NEAR(r.pose[1], pts[i].y, 1e-12) << what << " waypoint " << i;
    if (i > 0 && i + 1 < pts.size() && traj.reversed(i) != traj.reversed(i - 1)) {
      EXPECT_NEAR(r.v, 0.0, 1e-12) << what << ": at rest at the cusp " << i;
      // Just before and after the cusp the robot faces the same way.
      const double before = traj.sample(pts[i].t - 1e-3).pose[2], after = traj.sample(pts[i].t + 1e-3).pose[2];
      EXPECT_LT(std::abs(wrap_angle(after - before)), 0.01) << what << " cusp " << i;
    }
  }
}

TEST(Cusps, TheHeadingIsContinuousThroughTheIssuesCusps) {
  // trajectory: {type: waypoints, interpolation: cubic, motion: auto, points: [[0,0,0],[3,1.5,0],[6,0.5,-0.5]]}
  expect_continuous_through_cusps({{0, 0, 0}, {3, 1.5, 0}, {6, 0.5, -0.5}}, "the issue's cusp");
  // config/motions/three_point_turn.yaml
  expect_continuous_through_cusps({{0, 0, 0}, {4, 1.5, 0.8}, {8, 1.2, -0.3}, {12, 2.2, 0.8}}, "three-point turn");
  // a parallel park: along the kerb, then backwards into the space
  expect_continuous_through_cusps({{0, 0, 0}, {4, 2.0, 0}, {8, 1.0, -0.6}, {10, 0.4, -0.6}}, "parallel park");
  // a K-turn: up to the left, back down to the right, away
  expect_continuous_through_cusps({{0, 0, 0}, {3, 1.0, 1.0}, {6, 1.6, -0.2}, {9, 0.4, 1.4}}, "K-turn");
}

TEST(Cusps, EveryAngleBetweenTheLegs) {
  // The second leg turned by 95 ... 265 degrees from the first (all cusps: more than 90 degrees),
  // the collinear reversal (180) among them.
  for (int deg = 95; deg <= 265; deg += 10) {
    const double phi = deg * EIGEN_PI / 180;
    const Points pts = {{0, 0, 0}, {3, 1.5, 0}, {6, 1.5 + 1.2 * std::cos(phi), 1.2 * std::sin(phi)}};
    expect_continuous_through_cusps(pts, ("legs at " + std::to_string(deg) + " deg").c_str());
  }
}

TEST(Cusps, APathWithoutCuspsIsTheCubicItWas) {
  // No cusp, no quintic: the same samples to the bit as the plain cubic (the paper's and the
  // benchmark's paths do not move).
  const Points pts = {{0, 0, 0}, {2, 1, 0.5}, {4, 2, 0}, {6, 3, 0.4}};
  const WaypointTrajectory<double> autod(pts, WaypointTrajectory<double>::Interpolation::cubic, Motion::autodetect);
  const WaypointTrajectory<double> fwd(pts, WaypointTrajectory<double>::Interpolation::cubic, Motion::forward);
  for (double t = 0; t < 6.5; t += 0.01) {
    const ReferenceSample<double> a = autod.sample(t), b = fwd.sample(t);
    ASSERT_EQ(a.pose, b.pose) << t;
    ASSERT_EQ(a.omega, b.omega) << t;
    ASSERT_EQ(a.v_dot, b.v_dot) << t;
  }
}

}  // namespace
}  // namespace backstep
