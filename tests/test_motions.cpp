// The motions a robot really makes (issue 13): reversing and cusps, the
// reverse form of Kanayama's law, stopping at a pose, jerk limits and the
// watchdog that brakes.
#include "test_support.hpp"

#include <string>

#include "backstep/rk4.hpp"
#include "backstep/scenario.hpp"
#include "support/lyapunov_testing.hpp"

namespace backstep {
namespace {

template <class Scalar>
class Motions : public ::testing::Test {};
TYPED_TEST_SUITE(Motions, test::Scalars);

constexpr double kDeg = EIGEN_PI / 180;

// Pure pursuit, the peer baseline, keeps its published behaviour (Nav2's
// Regulated Pure Pursuit, pure_pursuit.hpp): it stops within its goal
// tolerance without turning to the goal heading, and runs no posture law.
bool is_pure_pursuit(const std::string& type) { return type == "pure-pursuit"; }

// V̇ under perfect velocity tracking is −K_x e_x² − |v_r| K_θ sin² e_θ / K_y
// for both signs of v_r (finite difference of V along the motion). With the
// paper's v_r K_θ sin e_θ it would be positive for v_r < 0.
TYPED_TEST(Motions, LyapunovDecreasesForBothSignsOfTheReferenceSpeed) {
  using S = TypeParam;
  test::Rng rng(13);
  int checked[2] = {0, 0};
  for (int i = 0; i < 4000; ++i) {
    const KanayamaGains<S> k{S(rng.uniform(0.1, 10)), S(rng.uniform(1, 100)), S(rng.uniform(0.5, 30))};
    const double sign = (i % 2) ? -1.0 : 1.0;
    const S vr = S(sign * rng.uniform(0.05, 2)), wr = S(rng.uniform(-2, 2));
    const Vec3<S> q(S(rng.uniform(-2, 2)), S(rng.uniform(-2, 2)), S(rng.uniform(-3, 3)));
    const Vec3<S> qr(q[0] + S(rng.uniform(-1, 1)), q[1] + S(rng.uniform(-1, 1)), S(rng.uniform(-3, 3)));
    const Vec3<S> e = tracking_error(qr, q);
    const Vec2<double> vc = kanayama_law(e, vr, wr, k).template cast<double>();
    const auto m = test::kanayama_lyapunov_along_motion(q.template cast<double>(), qr.template cast<double>(), vc,
                                                        double(vr), double(wr), double(k.k_y));
    const double se = std::sin(double(e[2]));
    const double Vdot = -double(k.k_x) * double(e[0]) * double(e[0]) -
                        std::abs(double(vr)) * double(k.k_theta) * se * se / double(k.k_y);
    const double tol = std::is_same<S, double>::value ? 1e-6 : 1e-3;
    EXPECT_NEAR(m.rate, Vdot, tol * (1 + std::abs(Vdot))) << i << " v_r = " << vr;
    if (Vdot < -1e-3) {
      EXPECT_LT(m.value_at_h, m.value) << i << " v_r = " << vr;
      ++checked[i % 2];
    }
  }
  EXPECT_GT(checked[0], 1500);
  EXPECT_GT(checked[1], 1500);
}

// Driving backwards on a curve from an offset, the kinematic loop converges
// and V never rises (removing the reverse correction makes it diverge).
TYPED_TEST(Motions, ReverseKinematicClosedLoopConverges) {
  using S = TypeParam;
  const KanayamaGains<S> k{S(1), S(55), S(15)};
  for (const double wr_d : {0.0, 0.2, -0.3}) {
    const S vr = S(-0.5), wr = S(wr_d);
    Vec3<S> q(S(0), S(0.3), S(0.4)), qr(S(0), S(0), S(0));
    double V_prev = 1e9;
    const S dt = S(0.001);
    for (int n = 0; n < 20000; ++n) {
      const Vec3<S> e = tracking_error(qr, q);
      const double V = kanayama_lyapunov(e, k.k_y);
      ASSERT_LE(V, V_prev + 1e-6) << n;
      V_prev = V;
      q = integrate_arc(q, kanayama_law(e, vr, wr, k), dt);
      qr = integrate_arc(qr, Vec2<S>(vr, wr), dt);
    }
    EXPECT_LT(tracking_error(qr, q).norm(), 1e-3) << wr_d;
  }
}

// Every reference obeys the unicycle: ṗ_r = v_r [cos θ_r, sin θ_r], θ̇_r = ω_r,
// backwards included (central differences of the samples).
template <class S>
void expect_unicycle_consistent(const Trajectory<S>& traj, double t0, double t1, const char* what) {
  const double h = 1e-4;
  const double tol = std::is_same<S, double>::value ? 1e-5 : 2e-2;
  for (double t = t0; t < t1; t += 0.0371) {
    const ReferenceSample<S> r = traj.sample(S(t)), a = traj.sample(S(t - h)), b = traj.sample(S(t + h));
    if (std::abs(double(r.v)) < 0.02) continue;  // the heading of a path at rest is a limit
    const double dx = double(b.pose[0] - a.pose[0]) / (2 * h), dy = double(b.pose[1] - a.pose[1]) / (2 * h);
    const double dth = double(wrap_angle(b.pose[2] - a.pose[2])) / (2 * h);
    EXPECT_NEAR(dx, double(r.v) * std::cos(double(r.pose[2])), tol * 10) << what << " t = " << t;
    EXPECT_NEAR(dy, double(r.v) * std::sin(double(r.pose[2])), tol * 10) << what << " t = " << t;
    EXPECT_NEAR(dth, double(r.omega), tol * 100) << what << " t = " << t;
  }
}

TYPED_TEST(Motions, BackwardReferencesObeyTheUnicycle) {
  using S = TypeParam;
  const LinearTrajectory<S> line(Vec2<S>::Zero(), S(0.7), S(-0.4));
  EXPECT_LT(line.sample(S(1)).v, S(0));
  EXPECT_NEAR(double(line.sample(S(2)).pose[2]), 0.7, 1e-6);  // faces its heading
  EXPECT_LT(double(line.sample(S(2)).pose[0]), 0.0);          // travels the other way
  expect_unicycle_consistent<S>(line, 0, 5, "line");
  const CircularTrajectory<S> circle(Vec2<S>::Zero(), S(1.5), S(-0.5), S(-EIGEN_PI / 2), 1);
  expect_unicycle_consistent<S>(circle, 0, 10, "circle");
  const std::vector<Waypoint<S>> three_point = {{S(0), S(0), S(0)},    {S(3), S(1.5), S(0.8)}, {S(6), S(1.2), S(-0.3)},
                                                {S(9), S(2.8), S(0.5)}};
  for (const auto interp : {WaypointTrajectory<S>::Interpolation::linear, WaypointTrajectory<S>::Interpolation::cubic})
    for (const Motion m : {Motion::forward, Motion::reverse, Motion::autodetect})
      expect_unicycle_consistent<S>(WaypointTrajectory<S>(three_point, interp, m), 0.01, 8.99, "waypoints");
  EXPECT_THROW(LinearTrajectory<S>(Vec2<S>::Zero(), S(0), S(0)), InvalidParameter);
  EXPECT_THROW(CircularTrajectory<S>(Vec2<S>::Zero(), S(1), S(0)), InvalidParameter);
}

// 2 m forwards, 1.5 m back: with auto the reference comes to rest at the
// cusp and turns round without a heading jump; forward-only flips it by π.
TYPED_TEST(Motions, AutoMotionBacksUpAtACuspWithoutAHeadingJump) {
  using S = TypeParam;
  const std::vector<Waypoint<S>> pts = {{S(0), S(0), S(0)}, {S(4), S(2), S(0)}, {S(7), S(0.5), S(0)}};
  const WaypointTrajectory<S> autod(pts, WaypointTrajectory<S>::Interpolation::cubic, Motion::autodetect);
  const WaypointTrajectory<S> fwd(pts, WaypointTrajectory<S>::Interpolation::cubic, Motion::forward);
  EXPECT_FALSE(autod.reversed(0));
  EXPECT_TRUE(autod.reversed(1));
  double max_step_auto = 0, max_step_fwd = 0, min_speed = 1e9;
  for (int k = 1; k < 700; ++k) {
    const double t = 0.01 * k;
    const auto a0 = autod.sample(S(t - 0.01)), a1 = autod.sample(S(t));
    max_step_auto = std::max(max_step_auto, std::abs(double(wrap_angle(a1.pose[2] - a0.pose[2]))));
    max_step_fwd = std::max(max_step_fwd,
                            std::abs(double(wrap_angle(fwd.sample(S(t)).pose[2] - fwd.sample(S(t - 0.01)).pose[2]))));
    if (t > 3.5 && t < 4.5) min_speed = std::min(min_speed, std::abs(double(a1.v)));
    if (t < 3.99) { EXPECT_GE(double(a1.v), 0.0) << t; }
    if (t > 4.01) { EXPECT_LE(double(a1.v), 0.0) << t; }
    EXPECT_NEAR(double(wrap_angle(a1.pose[2])), 0.0, 1e-5) << t;  // a straight line: the robot always faces +x
  }
  EXPECT_LT(max_step_auto, 1e-5);
  EXPECT_GT(max_step_fwd, 3.0);  // the pivot the issue reported
  EXPECT_LT(min_speed, 0.01);    // at rest at the cusp
  EXPECT_TRUE(autod.sample(S(8)).at_rest);
  EXPECT_FALSE(autod.sample(S(0)).at_rest);  // departing at the start time
  EXPECT_NEAR(double(wrap_angle(autod.sample(S(8)).pose[2])), 0.0, 1e-6);  // ends facing +x, backed in
}

// ---------------------------------------------------------------------------
// Closed loops with the full dynamics, every controller.

ScenarioConfig reverse_line() {
  ScenarioConfig s = paper_scenario("linear");
  s.name = "reverse_line";
  s.trajectory.speed = -0.5;
  s.initial_pose << 0.2, -0.2, EIGEN_PI / 4 + 0.3;
  return s;
}

ScenarioConfig reverse_circle() {
  ScenarioConfig s = paper_scenario("circular");
  s.name = "reverse_circle";
  s.trajectory.speed = -0.5;
  s.initial_pose << 0, -1.2, 0.2;
  s.duration = 30;
  return s;
}

ScenarioConfig three_point_turn() {
  ScenarioConfig s;
  s.name = "three_point_turn";
  s.trajectory.type = TrajectoryConfig::Type::waypoints;
  s.trajectory.interpolation = WaypointTrajectory<double>::Interpolation::cubic;
  s.trajectory.motion = Motion::autodetect;
  s.trajectory.waypoints = {{0, 0, 0}, {4, 1.5, 0.8}, {8, 1.2, -0.3}, {12, 2.2, 0.8}};
  s.initial_pose << 0, 0, 0;
  s.duration = 16;
  return s;
}

struct MotionRun {
  double final_position = 0, final_heading = 0, late_position = 0;
  int faults = 0;
  bool finite = true;
};

MotionRun run_scenario(const ScenarioConfig& s, const std::string& type, double late_from) {
  ScenarioRun<double> run(s, type);
  MotionRun r;
  r.faults = int(run.simulation().run());
  for (const auto& row : run.simulation().log()) {
    const Vec3<double> e = Simulation<double>::true_error(row);
    if (!std::isfinite(row.tau_r) || !std::isfinite(row.tau_l)) r.finite = false;
    if (row.t >= late_from) r.late_position = std::max(r.late_position, std::hypot(e[0], e[1]));
  }
  const Vec3<double> e = Simulation<double>::true_error(run.simulation().log().back());
  r.final_position = std::hypot(e[0], e[1]);
  r.final_heading = std::abs(e[2]);
  return r;
}

TEST(MotionsClosedLoop, EveryControllerTracksBackwards) {
  for (const ScenarioConfig& s : {reverse_line(), reverse_circle()})
    for (const std::string& type : controller_types()) {
      const MotionRun r = run_scenario(s, type, s.duration - 5);
      EXPECT_TRUE(r.finite) << s.name << " " << type;
      EXPECT_EQ(r.faults, 0) << s.name << " " << type;
      EXPECT_LT(r.late_position, 0.02) << s.name << " " << type;
      EXPECT_LT(r.final_heading, 0.05) << s.name << " " << type;
    }
}

TEST(MotionsClosedLoop, EveryControllerDrivesAThreePointTurn) {
  const ScenarioConfig s = three_point_turn();
  for (const std::string& type : controller_types()) {
    const MotionRun r = run_scenario(s, type, 0);
    EXPECT_TRUE(r.finite) << type;
    if (is_pure_pursuit(type)) {  // slows down at each cusp and stops within its goal tolerance
      const double tolerance = PurePursuitParams<double>().goal_tolerance;
      EXPECT_LT(r.final_position, tolerance + 0.01) << type;
      continue;
    }
    EXPECT_LT(r.late_position, 0.1) << type;  // all along, through both cusps
    EXPECT_LT(r.final_position, 0.01) << type;
    EXPECT_LT(r.final_heading, 1 * kDeg) << type;
  }
}

// A goal at rest from 0.2 m sideways and 30° off: within 1 cm and 1°, every
// controller, for a goal faced forwards and one backed into; the posture
// law runs throughout and v_c changes sign at most twice (no chattering).
ScenarioConfig stop_at_pose(bool backed_in) {
  ScenarioConfig s;
  s.name = backed_in ? "stop_at_pose_reverse" : "stop_at_pose";
  s.trajectory.type = TrajectoryConfig::Type::waypoints;
  s.trajectory.interpolation = WaypointTrajectory<double>::Interpolation::cubic;
  s.trajectory.motion = backed_in ? Motion::reverse : Motion::forward;
  // At rest from t = 0 at (0, 0), facing +x (forward) or −x (backed in along +x).
  s.trajectory.waypoints = {{-2, -1, 0}, {-1e-3, 0, 0}};
  const double goal_heading = backed_in ? EIGEN_PI : 0.0;
  s.initial_pose << 0, 0.2, goal_heading + 30 * kDeg;
  s.duration = 15;
  return s;
}

TEST(MotionsClosedLoop, EveryControllerStopsAtAPoseForwardsAndBackwards) {
  for (const bool backed_in : {false, true})
    for (const std::string& type : controller_types()) {
      if (is_pure_pursuit(type)) continue;
      const ScenarioConfig s = stop_at_pose(backed_in);
      ScenarioRun<double> run(s, type);
      run.simulation().run();
      int sign_changes = 0;
      double last_v = 0;
      for (const auto& row : run.simulation().log()) {
        ASSERT_TRUE(has(Status(unsigned(row.status)), Status::posture)) << type << " t = " << row.t;
        ASSERT_TRUE(std::isfinite(row.tau_r) && std::isfinite(row.tau_l));
        if (std::abs(row.v_c) > 1e-3) {
          if (last_v != 0 && (row.v_c > 0) != (last_v > 0)) ++sign_changes;
          last_v = row.v_c;
        }
      }
      const Vec3<double> e = Simulation<double>::true_error(run.simulation().log().back());
      EXPECT_LT(std::hypot(e[0], e[1]), 0.01) << s.name << " " << type;
      EXPECT_LT(std::abs(e[2]), 1 * kDeg) << s.name << " " << type;
      EXPECT_LE(sign_changes, 2) << s.name << " " << type;
    }
}

// Aicardi et al.'s V = ½(ρ² + α² + h ψ²) decreases along the unicycle
// driven by the posture law, in both directions.
TYPED_TEST(Motions, PostureLyapunovDecreases) {
  using S = TypeParam;
  const PostureGains<S> g;
  test::Rng rng(7);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3<S> goal(S(rng.uniform(-1, 1)), S(rng.uniform(-1, 1)), S(rng.uniform(-3, 3)));
    const Vec3<S> q(S(rng.uniform(-1, 1)), S(rng.uniform(-1, 1)), S(rng.uniform(-3, 3)));
    const S d = (i % 2) ? S(-1) : S(1);
    const Vec3<S> e = tracking_error(goal, q);
    const Vec3<S> p0 = posture_coordinates(e, d);
    if (std::abs(double(p0[2])) > 2.8 || double(p0[0]) < 0.05) continue;  // away from ψ = ±π and ρ = 0
    const Vec2<double> vc = posture_law(e, d, g).template cast<double>();
    const auto V = [&](double hh) {
      const Vec3<double> a = rk4_step([&](double, const Vec3<double>& x) { return pose_rate(x, vc); }, 0.0,
                                      Vec3<double>(q.template cast<double>()), hh);
      const Vec3<double> pc = posture_coordinates(tracking_error(Vec3<double>(goal.template cast<double>()), a), double(d));
      return posture_lyapunov(pc, double(g.k_psi));
    };
    const double h = 1e-5;
    const double Vdot = (V(h) - V(-h)) / (2 * h);
    const double expected = -double(g.k_rho) * std::pow(std::cos(double(p0[1])) * double(p0[0]), 2) -
                            double(g.k_alpha) * double(p0[1]) * double(p0[1]);
    const double tol = std::is_same<S, double>::value ? 1e-5 : 2e-2;
    EXPECT_NEAR(Vdot, expected, tol * (1 + std::abs(expected))) << i;
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

// ---------------------------------------------------------------------------
// Jerk limits: v_c of Kanayama's law is v_r when the error is zero, so a
// reference speed profile is the target the limiter follows.

template <class S>
struct JerkRun {
  std::vector<double> v, a;
};

template <class S>
JerkRun<S> follow(const VelocityLimits<S>& lim, const std::vector<double>& target, S dt) {
  KanayamaController<S> c(lim);
  JerkRun<S> r;
  KanayamaOutput<S> out;
  for (double u : target) {
    ReferenceSample<S> ref;
    ref.v = S(u);
    c.step_from_error(ref, Vec3<S>::Zero(), KanayamaGains<S>{}, dt, out);
    r.v.push_back(double(out.command[0]));
    r.a.push_back(double(out.command_rate[0]));
  }
  return r;
}

TYPED_TEST(Motions, JerkLimitRampsTheAccelerationAndNeverOvershoots) {
  using S = TypeParam;
  const S dt = S(0.01);
  VelocityLimits<S> lim;
  lim.v_max = S(1);
  lim.accel_max = S(2);
  lim.jerk_max = S(10);
  const double jdt = double(lim.jerk_max * dt), eps = std::is_same<S, double>::value ? 1e-9 : 1e-4;
  // The rate is a difference of commands: in float it resolves 1 ulp of
  // v_max over dt (1.2e-5 m/s² here); the stopping profile's rounding
  // lands within a few tens of those.
  const double a_res = std::is_same<S, double>::value
                           ? 1e-9
                           : 32 * double(std::numeric_limits<float>::epsilon()) * double(lim.v_max) / double(dt);
  // A step to 0.8 m/s, later a step down to −0.5, a step above v_max, then
  // a target that flips every period.
  std::vector<double> target;
  for (int k = 0; k < 200; ++k) target.push_back(0.8);
  for (int k = 0; k < 200; ++k) target.push_back(-0.5);
  for (int k = 0; k < 200; ++k) target.push_back(5.0);
  for (int k = 0; k < 100; ++k) target.push_back(k % 2 ? 1.0 : -1.0);
  const JerkRun<S> r = follow(lim, target, dt);
  double prev_a = 0, peak_a = 0;
  int ramp = 0;
  for (std::size_t k = 0; k < r.v.size(); ++k) {
    ASSERT_LE(std::abs(r.v[k]), double(lim.v_max) * (1 + eps)) << k;
    ASSERT_LE(std::abs(r.a[k]), double(lim.accel_max) * (1 + eps)) << k;  // never 2×
    ASSERT_LE(std::abs(r.a[k] - prev_a), jdt * (1 + eps) + a_res) << k;   // every period, not the first only
    if (k < 200) {
      ASSERT_LE(r.v[k], 0.8 + eps) << k;  // no overshoot of the target
      if (std::abs(r.a[k] - prev_a) > 0.5 * jdt) ++ramp;
    }
    if (k >= 200 && k < 400) { ASSERT_GE(r.v[k], -0.5 - eps) << k; }
    peak_a = std::max(peak_a, std::abs(r.a[k]));
    prev_a = r.a[k];
  }
  EXPECT_NEAR(r.v[199], 0.8, 1e-4);
  EXPECT_NEAR(r.v[399], -0.5, 1e-4);
  EXPECT_NEAR(r.v[599], 1.0, 1e-4);
  EXPECT_NEAR(peak_a, double(lim.accel_max), 1e-4);  // the limit is reached, not exceeded
  EXPECT_GE(ramp, 2 * int(double(lim.accel_max) / jdt) - 2);  // the jerk limit holds over the whole ramp, up and down
}

// A target that is itself a jerk step (a ramp starting abruptly): the
// acceleration builds up at the jerk limit and stays within accel_max.
TYPED_TEST(Motions, JerkLimitOnAJerkStep) {
  using S = TypeParam;
  const S dt = S(0.01);
  VelocityLimits<S> lim;
  lim.accel_max = S(1);
  lim.jerk_max = S(5);
  std::vector<double> target;
  for (int k = 0; k < 300; ++k) target.push_back(k < 50 ? 0.0 : std::min(1.2, 2.0 * (k - 50) * 0.01));
  const JerkRun<S> r = follow(lim, target, dt);
  const double eps = std::is_same<S, double>::value ? 1e-9 : 1e-4;
  double prev_a = 0;
  for (std::size_t k = 0; k < r.v.size(); ++k) {
    ASSERT_LE(std::abs(r.a[k]), double(lim.accel_max) * (1 + eps)) << k;
    ASSERT_LE(std::abs(r.a[k] - prev_a), double(lim.jerk_max * dt) * (1 + eps) + eps) << k;
    ASSERT_LE(r.v[k], 1.2 + eps) << k;
    prev_a = r.a[k];
  }
  EXPECT_NEAR(r.v.back(), 1.2, 1e-4);
}

// Without jerk limits the limiter is the one of before (bit for bit).
TYPED_TEST(Motions, InfiniteJerkLimitChangesNothing) {
  using S = TypeParam;
  VelocityLimits<S> lim;
  std::vector<double> target;
  for (int k = 0; k < 100; ++k) target.push_back(k < 50 ? 1.0 : -0.3);
  const JerkRun<S> a = follow(lim, target, S(0.01));
  for (std::size_t k = 1; k < a.v.size(); ++k) {
    const double expected_step = std::min(double(lim.accel_max) * 0.01, std::abs(target[k] - a.v[k - 1]));
    EXPECT_NEAR(std::abs(a.v[k] - a.v[k - 1]), expected_step, 1e-6) << k;
  }
}

// ---------------------------------------------------------------------------
// The watchdog: a 0.5 s blackout at 0.5 m/s.

ScenarioConfig blackout() {
  ScenarioConfig s = paper_scenario("linear");
  s.name = "blackout";
  s.initial_pose << 0, 0, EIGEN_PI / 4;
  s.duration = 12;
  s.sensors.blackout << 5, 5.5;
  s.controller.watchdog_timeout = 0.1;
  return s;
}

TEST(MotionsWatchdog, EveryControllerBrakesToRestAndTracksAgain) {
  const ScenarioConfig s = blackout();
  const double a = s.controller.backstepping.limits.accel_max;
  for (const std::string& type : controller_types()) {
    ScenarioRun<double> run(s, type);
    run.simulation().run();
    const auto& log = run.simulation().log();
    bool braking = false, holding = false;
    Vec2<double> at_brake = Vec2<double>::Zero();
    double v_brake = 0, distance = 0, last_v = 0;
    for (const auto& row : log) {
      const Status st = Status(unsigned(row.status));
      ASSERT_TRUE(std::isfinite(row.tau_r) && std::isfinite(row.tau_l)) << type << " t = " << row.t;
      if (has(st, Status::watchdog_braking) && !braking) {
        braking = true;
        at_brake << row.x, row.y;
        v_brake = row.v;
        EXPECT_NEAR(row.t, 5.1, 0.011) << type;  // the timeout after the last measurement
      }
      if (has(st, Status::watchdog_holding)) {
        holding = true;
        distance = std::max(distance, std::hypot(row.x - at_brake[0], row.y - at_brake[1]));
        last_v = row.v;
      }
      if (row.t < 5 || row.t >= 5.5) { EXPECT_FALSE(has(st, Status::watchdog_braking) || has(st, Status::watchdog_holding)); }
    }
    EXPECT_TRUE(braking && holding) << type;
    EXPECT_GT(v_brake, 0.4) << type;
    // Braking at a from v_brake covers v²/(2a); a period's slack for the start.
    EXPECT_LT(distance, v_brake * v_brake / (2 * a) + v_brake * s.control_period) << type;
    EXPECT_LT(std::abs(last_v), 0.02) << type;
    const Vec3<double> e = Simulation<double>::true_error(log.back());
    // Tracks again, pure pursuit too (its path window follows the reference's time).
    EXPECT_LT(std::hypot(e[0], e[1]), 0.05) << type;
  }
}

// The brake decelerates at accel_max, no harder and no softer: on the
// nominal robot (the plant is the model the braking torque is computed
// for, no friction, the torque within its limit) the speed falls by
// accel_max · T each period from the speed at the brake's start v_b, so
// the robot covers v_b²/(2 a) along its path before it rests. The
// discretisation moves that by less than a T² / 8 (the last, partial
// period) plus what the 0.1 s of coasting before the brake changed the
// speed the brake plans from: a hundredth of v_b T is ample.
TYPED_TEST(Motions, WatchdogStopsInTheBrakingDistanceOfAccelMax) {
  using S = TypeParam;
  const ScenarioConfig s = blackout();
  const double a = s.controller.backstepping.limits.accel_max, T = s.control_period;
  ScenarioRun<S> run(s, "fixed");
  run.simulation().run();
  const auto& log = run.simulation().log();
  double v_brake = -1, path = 0;
  int braking_periods = 0;
  for (std::size_t k = 1; k < log.size(); ++k) {
    const Status st = Status(unsigned(log[k - 1].status));
    if (!has(st, Status::watchdog_braking) && !has(st, Status::watchdog_holding)) continue;
    if (v_brake < 0) v_brake = double(log[k - 1].v);
    EXPECT_FALSE(has(st, Status::torque_saturated));  // the profile the model asked for
    braking_periods += has(st, Status::watchdog_braking);
    // The path over period k − 1 (the robot drives straight on the line: the
    // chord is the arc to far below the tolerance).
    path += std::hypot(double(log[k].x - log[k - 1].x), double(log[k].y - log[k - 1].y));
  }
  ASSERT_GT(v_brake, 0.4);
  const double stop = v_brake * v_brake / (2 * a);
  // float: each period's chord is a difference of ~3 m positions (2.4e-7 each), over ~50 periods
  const double tol = a * T * T / 8 + 0.01 * v_brake * T + (std::is_same<S, float>::value ? 3e-5 : 0.0);
  std::printf("  [watchdog] v_b %.4f m/s: path %.6f m, v_b^2/(2a) %.6f m, tolerance %.2e\n", v_brake, path, stop, tol);
  EXPECT_NEAR(path, stop, tol);
  // and in v_b / (a T) periods, rounded up
  EXPECT_NEAR(braking_periods, std::ceil(v_brake / (a * T)), 1);
}

// Without the watchdog a blackout coasts on zero torque, as before.
TEST(MotionsWatchdog, OffByDefaultTheRobotCoasts) {
  ScenarioConfig s = blackout();
  s.controller.watchdog_timeout = std::numeric_limits<double>::infinity();
  ScenarioRun<double> run(s, "fixed");
  run.simulation().run();
  for (const auto& row : run.simulation().log())
    if (row.t >= 5 && row.t < 5.5) {
      EXPECT_TRUE(is_fault(Status(unsigned(row.status))));
      EXPECT_EQ(row.tau_r, 0.0);
    }
}

TYPED_TEST(Motions, StepsAllocateNothing) {
  using S = TypeParam;
  ScenarioConfig w = blackout();
  w.controller.backstepping.limits.jerk_max = 20;
  w.controller.backstepping.limits.angular_jerk_max = 200;
  for (const ScenarioConfig& s : {three_point_turn(), stop_at_pose(true), w})
    for (const std::string& type : controller_types()) {
      ScenarioRun<S> run(s, type);
      for (int k = 0; k < 10; ++k) run.simulation().step();
      test::NoAllocationScope guard;
      while (!run.simulation().done()) run.simulation().step();
      EXPECT_EQ(guard.allocations(), 0) << s.name << " " << type;
    }
}

}  // namespace
}  // namespace backstep
