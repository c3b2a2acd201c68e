// Regulated Pure Pursuit (pure_pursuit.hpp): its geometry against cases
// worked by hand, the law's decisions (regulation, approach, rotate to
// heading, reversing), the cost claim of the path window, and convergence
// on the paper's four scenarios.
#include "test_support.hpp"

#include <cmath>
#include <memory>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

template <class Scalar>
class PurePursuitGeometry : public ::testing::Test {};
TYPED_TEST_SUITE(PurePursuitGeometry, test::Scalars);

template <class S>
double tol() {
  return std::is_same<S, double>::value ? 1e-12 : 1e-5;
}
/// For results of a few dozen operations (a carrot, a command).
template <class S>
double loose() {
  return std::is_same<S, double>::value ? 1e-9 : 2e-5;
}

/// Nav2's lookahead (t_L 1.5 s, L in [0.3, 0.9] m), which the hand-worked
/// cases below use; the defaults are tuned shorter for this robot.
template <class S>
PurePursuitParams<S> nav2() {
  PurePursuitParams<S> p;
  p.lookahead_time = S(1.5);
  p.min_lookahead_distance = S(0.3);
  p.max_lookahead_distance = S(0.9);
  return p;
}

// The arc leaves the robot along +x and passes through the carrot; its
// centre is (0, 1/κ). (1, 1): the quarter circle of radius 1 about (0, 1),
// κ = 2·1/2 = 1. (0.6, 0.8): d = 1, κ = 1.6, centre (0, 0.625), and
// 0.6² + (0.8 − 0.625)² = 0.390625 = 0.625². Straight ahead: 0. Mirrored:
// −κ. Behind, (−1, 1): the same circle, κ = 1.
TYPED_TEST(PurePursuitGeometry, CurvatureOfTheArcThroughTheCarrot) {
  using S = TypeParam;
  EXPECT_NEAR(double(pure_pursuit_curvature(Vec2<S>(1, 1))), 1.0, tol<S>());
  EXPECT_NEAR(double(pure_pursuit_curvature(Vec2<S>(S(0.6), S(0.8)))), 1.6, tol<S>());
  EXPECT_NEAR(double(pure_pursuit_curvature(Vec2<S>(S(0.6), S(-0.8)))), -1.6, tol<S>());
  EXPECT_EQ(double(pure_pursuit_curvature(Vec2<S>(2, 0))), 0.0);
  EXPECT_NEAR(double(pure_pursuit_curvature(Vec2<S>(-1, 1))), 1.0, tol<S>());
  EXPECT_EQ(double(pure_pursuit_curvature(Vec2<S>(S(1e-4), S(1e-4)))), 0.0);  // closer than 1 mm: undefined
  // Every carrot lies on the arc it defines: x² + (y − 1/κ)² = 1/κ².
  test::Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    const Vec2<S> c(S(rng.uniform(-2, 2)), S(rng.uniform(-2, 2)));
    if (std::abs(double(c[1])) < 1e-2) continue;
    const double r = 1.0 / double(pure_pursuit_curvature(c));
    EXPECT_NEAR(double(c[0]) * double(c[0]) + (double(c[1]) - r) * (double(c[1]) - r), r * r,
                loose<S>() * (1 + r * r));
  }
}

// Circle of radius 1 about the origin. From (0, 0) to (2, 0): (1, 0). From
// (0.5, 0) up to (0.5, 2): (0.5, √3/2). Along the diagonal to (1, 1):
// (√½, √½). From (−0.5, 0) to (2, 0), the linear term negative: (1, 0).
TYPED_TEST(PurePursuitGeometry, WhereTheLookaheadCircleLeavesASegment) {
  using S = TypeParam;
  const Vec2<S> o = Vec2<S>::Zero();
  auto near = [](const Vec2<S>& a, double x, double y) {
    return std::hypot(double(a[0]) - x, double(a[1]) - y) < tol<S>();
  };
  EXPECT_TRUE(near(circle_segment_exit(o, Vec2<S>(0, 0), Vec2<S>(2, 0), S(1)), 1, 0));
  EXPECT_TRUE(near(circle_segment_exit(o, Vec2<S>(S(0.5), 0), Vec2<S>(S(0.5), 2), S(1)), 0.5, std::sqrt(0.75)));
  EXPECT_TRUE(near(circle_segment_exit(o, Vec2<S>(0, 0), Vec2<S>(1, 1), S(1)), std::sqrt(0.5), std::sqrt(0.5)));
  EXPECT_TRUE(near(circle_segment_exit(o, Vec2<S>(S(-0.5), 0), Vec2<S>(2, 0), S(1)), 1, 0));
  EXPECT_TRUE(near(circle_segment_exit(o, Vec2<S>(S(0.5), 0), Vec2<S>(2, 0), S(1)), 1, 0));
  // About another centre, r = 0.5: from (3, 2) to (3, 5) leaves at (3, 2.5).
  EXPECT_TRUE(near(circle_segment_exit(Vec2<S>(3, 2), Vec2<S>(3, 2), Vec2<S>(3, 5), S(0.5)), 3, 2.5));
}

// Nav2's defaults: t_L 1.5 s clamped to [0.3, 0.9] m; R_min 0.9 m. The
// tuned defaults: t_L 0.3 s in [0.1, 0.5] m.
TYPED_TEST(PurePursuitGeometry, LookaheadScalesWithSpeedAndRegulationWithCurvature) {
  using S = TypeParam;
  const PurePursuitParams<S> tuned;
  EXPECT_NEAR(double(lookahead_distance(S(0), tuned)), 0.1, tol<S>());
  EXPECT_NEAR(double(lookahead_distance(S(0.5), tuned)), 0.15, tol<S>());
  EXPECT_NEAR(double(lookahead_distance(S(2), tuned)), 0.5, tol<S>());
  const PurePursuitParams<S> p = nav2<S>();
  EXPECT_NEAR(double(lookahead_distance(S(0), p)), 0.3, tol<S>());
  EXPECT_NEAR(double(lookahead_distance(S(0.4), p)), 0.6, tol<S>());
  EXPECT_NEAR(double(lookahead_distance(S(-0.4), p)), 0.6, tol<S>());  // backwards: |v|
  EXPECT_NEAR(double(lookahead_distance(S(1), p)), 0.9, tol<S>());
  // R = 0.5 < 0.9: 0.5 · 0.5/0.9; R = 1 and R = 0.9: unchanged; R_min = 0: off.
  EXPECT_NEAR(double(curvature_regulated_speed(S(0.5), S(2), S(0.9))), 0.5 * 0.5 / 0.9, tol<S>());
  EXPECT_NEAR(double(curvature_regulated_speed(S(0.5), S(-2), S(0.9))), 0.5 * 0.5 / 0.9, tol<S>());
  EXPECT_EQ(double(curvature_regulated_speed(S(0.5), S(1), S(0.9))), 0.5);
  EXPECT_EQ(double(curvature_regulated_speed(S(0.5), S(2), S(0))), 0.5);
  // Approach: 0.3 m of path left (< 0.6), 0.25 m to go: 0.5 · 0.25/0.6; not below 0.05; far: unchanged.
  EXPECT_NEAR(double(approach_speed(S(0.5), S(0.3), S(0.25), p)), 0.5 * 0.25 / 0.6, tol<S>());
  EXPECT_NEAR(double(approach_speed(S(0.5), S(0.3), S(0.01), p)), 0.05, tol<S>());
  EXPECT_EQ(double(approach_speed(S(0.5), S(0.7), S(0.25), p)), 0.5);
  EXPECT_NEAR(double(approach_speed(S(0.02), S(0.3), S(0.01), p)), 0.02, tol<S>());  // never faster than asked
}

// A robot 0.2 m above the straight path y = 0 sampled every 0.1 m: the
// closest point is (0, 0), and the carrot the point of y = 0 at 0.5 m from
// the robot, (√(0.25 − 0.04), 0) = (0.4583, 0).
TYPED_TEST(PurePursuitGeometry, CarrotOnAPolyline) {
  using S = TypeParam;
  struct Pt {
    S x, y, v;
  };
  Pt pts[12];
  S d2[12];
  const Vec2<S> robot(0, S(0.2));
  for (int j = 0; j < 12; ++j) {
    pts[j] = {S(0.1) * S(j - 1), S(0), S(1)};
    d2[j] = (pts[j].x - robot[0]) * (pts[j].x - robot[0]) + (pts[j].y - robot[1]) * (pts[j].y - robot[1]);
  }
  const auto points = [&](int j) { return pts[j]; };
  const Vec2<S> c = find_carrot<S>(points, d2, 1, 11, robot, S(0.5));
  EXPECT_NEAR(double(c[0]), std::sqrt(0.21), tol<S>());
  EXPECT_NEAR(double(c[1]), 0.0, tol<S>());
  // The closest point already farther than L: the carrot is the closest point.
  const Vec2<S> far = find_carrot<S>(points, d2, 1, 11, robot, S(0.1));
  EXPECT_NEAR(double(far[0]), 0.0, tol<S>());
  // No point L away: the last one.
  const Vec2<S> last = find_carrot<S>(points, d2, 1, 11, robot, S(5));
  EXPECT_NEAR(double(last[0]), 1.0, tol<S>());
}

// ---------------------------------------------------------------------------
// The controller's decisions, on a straight reference along +x at 0.5 m/s.

/// x_r = x0 + v t along +x (v < 0: driven backwards, heading still +x).
template <class S>
class StraightLine final : public Trajectory<S> {
 public:
  explicit StraightLine(S speed, S stop_time = S(1e9)) : speed_(speed), stop_(stop_time) {}
  ReferenceSample<S> sample(S t) const noexcept override {
    ++samples;
    ReferenceSample<S> r;
    const S tt = std::min(t, stop_);
    r.pose << speed_ * tt, S(0), S(0);
    r.v = t < stop_ ? speed_ : S(0);
    return r;
  }
  mutable long samples = 0;

 private:
  S speed_, stop_;
};

template <class S>
struct Fixture {
  std::shared_ptr<StraightLine<S>> path;
  std::unique_ptr<PurePursuitController<S>> c;
  explicit Fixture(S speed, PurePursuitParams<S> p = nav2<S>(), S stop_time = S(1e9))
      : path(std::make_shared<StraightLine<S>>(speed, stop_time)),
        c(std::make_unique<PurePursuitController<S>>(p, BacksteppingParams<S>{}, path)) {}
  /// One step at time 0 from `state`; the law's unlimited command.
  Vec2<S> first_command(const PlantState<S>& state, Status* status = nullptr) {
    c->reset(state);
    ControlOutput<S> out;
    const Status s = c->step(path->sample(S(0)), state, S(0.01), out);
    if (status) *status = s;
    return c->core().kinematic_output().unlimited;
  }
};

// Nav2's lookahead. Robot 0.25 m right of the path at the reference,
// heading +x, v = 0.4: L = 0.6, the carrot (√(0.36 − 0.0625), 0.25) = (0.5454, 0.25) in the robot
// frame, κ = 2·0.25/0.36 = 1.3889 (R = 0.72 < 0.9), so the speed 0.5 is
// regulated to 0.5 · 0.72/0.9 = 0.4, ω = 0.4 κ = 0.5556. Bearing 24.6°: no
// turn on the spot.
TYPED_TEST(PurePursuitGeometry, LateralOffsetGivesTheHandDerivedArc) {
  using S = TypeParam;
  Fixture<S> f(S(0.5));
  PlantState<S> x;
  x << 0, S(-0.25), 0, S(0.4), 0;
  const Vec2<S> u = f.first_command(x);
  const PursuitState<S>& st = f.c->pursuit_state();
  EXPECT_NEAR(double(st.lookahead), 0.6, tol<S>());
  EXPECT_NEAR(double(st.carrot[0]), std::sqrt(0.36 - 0.0625), loose<S>());
  EXPECT_NEAR(double(st.carrot[1]), 0.25, loose<S>());
  EXPECT_NEAR(double(st.curvature), 2 * 0.25 / 0.36, loose<S>());
  EXPECT_NEAR(double(u[0]), 0.4, loose<S>());
  EXPECT_NEAR(double(u[1]), 0.4 * 2 * 0.25 / 0.36, loose<S>());
  EXPECT_FALSE(st.rotating);
  EXPECT_EQ(st.closest, 0);
  // On the path at the reference, aligned: straight on at v_r.
  PlantState<S> on;
  on << 0, 0, 0, S(0.5), 0;
  const Vec2<S> straight = f.first_command(on);
  EXPECT_NEAR(double(straight[0]), 0.5, tol<S>());
  EXPECT_NEAR(double(straight[1]), 0.0, tol<S>());
}

// The along-track term: 0.2 m behind the reference on the path, k_s = 1:
// speed 0.5 + 0.2 = 0.7; with k_s = 0, 0.5 (a pure path follower).
TYPED_TEST(PurePursuitGeometry, AlongTrackTermKeepsTheSchedule) {
  using S = TypeParam;
  PlantState<S> x;
  x << S(-0.2), 0, 0, S(0.5), 0;
  Fixture<S> timed(S(0.5));
  EXPECT_NEAR(double(timed.first_command(x)[0]), 0.7, loose<S>());
  PurePursuitParams<S> p = nav2<S>();
  p.along_track_gain = 0;
  Fixture<S> pure(S(0.5), p);
  EXPECT_NEAR(double(pure.first_command(x)[0]), 0.5, loose<S>());
}

// Heading +y, path along +x ahead: the carrot is 90° to the right, beyond
// φ_min = 45°: turn on the spot at −ω_rot = −1.8 rad/s (√(2 α_max φ) =
// √(2·30·π/2) ≈ 9.7 is larger). Off: the arc law instead.
TYPED_TEST(PurePursuitGeometry, FarOffHeadingTurnsOnTheSpot) {
  using S = TypeParam;
  Fixture<S> f(S(0.5));
  PlantState<S> x;
  x << 0, 0, S(EIGEN_PI / 2), 0, 0;
  const Vec2<S> u = f.first_command(x);
  EXPECT_TRUE(f.c->pursuit_state().rotating);
  EXPECT_EQ(double(u[0]), 0.0);
  EXPECT_NEAR(double(u[1]), -1.8, tol<S>());
  PurePursuitParams<S> p = nav2<S>();
  p.rotate_to_heading = false;
  Fixture<S> g(S(0.5), p);
  const Vec2<S> arc = g.first_command(x);
  EXPECT_FALSE(g.c->pursuit_state().rotating);
  EXPECT_GT(double(arc[0]), 0.0);
  EXPECT_LT(double(arc[1]), 0.0);
}

// A reference driven backwards (v_r = −0.5, heading +x, moving to −x), the
// robot 0.25 m right of it: the carrot is behind, (−0.5454, 0.25), the same
// κ = 1.3889, the bearing from the direction of travel 24.6°: v = −0.4,
// ω = v κ = −0.5556 (backing towards the path turns the heading clockwise).
TYPED_TEST(PurePursuitGeometry, ReversingFollowsTheArcBackwards) {
  using S = TypeParam;
  Fixture<S> f(S(-0.5));
  PlantState<S> x;
  x << 0, S(-0.25), 0, S(-0.4), 0;
  const Vec2<S> u = f.first_command(x);
  const PursuitState<S>& st = f.c->pursuit_state();
  EXPECT_EQ(double(st.direction), -1.0);
  EXPECT_FALSE(st.rotating);
  EXPECT_NEAR(double(st.carrot[0]), -std::sqrt(0.36 - 0.0625), loose<S>());
  EXPECT_NEAR(double(u[0]), -0.4, loose<S>());
  EXPECT_NEAR(double(u[1]), -0.4 * 2 * 0.25 / 0.36, loose<S>());
}

// The reference has stopped at x = 1 (at t = 2 s); the robot is on the
// path 0.25 m short of it. The path ends within the window with 0.25 m of
// it left (< d_app = 0.6 m), so the speed the along-track term asks for,
// v_r + k_s e_x = 0 + 0.25 m/s, is scaled by 0.25/0.6. Within the goal
// tolerance (0.05 m) of the end: a stop.
TYPED_TEST(PurePursuitGeometry, ApproachSlowsDownAndStopsAtTheEnd) {
  using S = TypeParam;
  Fixture<S> f(S(0.5), nav2<S>(), S(2));
  PlantState<S> x;
  x << S(0.75), 0, 0, S(0.2), 0;
  // Start the controller's clock at 3 s (past the end) with valid steps.
  f.c->reset(x);
  ControlOutput<S> out;
  for (int k = 0; k < 300; ++k) f.c->step(f.path->sample(S(k) * S(0.01)), x, S(0.01), out);
  f.c->step(f.path->sample(S(3)), x, S(0.01), out);
  const PursuitState<S>& st = f.c->pursuit_state();
  EXPECT_TRUE(st.path_ends);
  EXPECT_NEAR(double(st.speed), 0.25 * 0.25 / 0.6, loose<S>());
  x[0] = S(0.97);
  f.c->step(f.path->sample(S(3.01)), x, S(0.01), out);
  EXPECT_TRUE(f.c->pursuit_state().stopped);
  EXPECT_EQ(double(f.c->core().kinematic_output().unlimited.norm()), 0.0);
}

// The cost claim: a step samples only the grid points that entered the
// window. Δτ = 4 s / 64 = 62.5 ms, dt = 10 ms: 1000 steps (10 s) take 64
// points at reset and 159 more, not 64 a step, besides the one sample a
// step that checks the reference's time (a constant, not the window's).
TYPED_TEST(PurePursuitGeometry, PathWindowSamplesOnlyNewGridPoints) {
  using S = TypeParam;
  Fixture<S> f(S(0.5));
  PlantState<S> x;
  x << 0, S(-0.1), 0, S(0.5), 0;
  f.c->reset(x);
  const long at_reset = f.path->samples;
  EXPECT_EQ(at_reset, 64);
  ControlOutput<S> out;
  ReferenceSample<S> ref = f.path->sample(S(0));  // the loop's own reference samples are not the window's
  for (int k = 0; k < 1000; ++k) {
    ref.pose[0] = S(0.5) * S(k) * S(0.01);
    ASSERT_FALSE(is_fault(f.c->step(ref, x, S(0.01), out)));
  }
  // The last step's window ends at grid point ⌊9.99/0.0625⌋ + 64 = 223: 159 new grid points, and one
  // sample a step at the clock, to check that the reference is the path's there (it is: no catching up).
  EXPECT_EQ(f.path->samples - at_reset - 1, 159 + 1000);
  EXPECT_NEAR(double(f.c->clock()), 10.0, loose<S>());
}

TYPED_TEST(PurePursuitGeometry, InvalidParametersNameTheirKey) {
  using S = TypeParam;
  auto key_of = [](PurePursuitParams<S> p) {
    try {
      PurePursuitController<S> c(p, BacksteppingParams<S>{}, std::make_shared<StraightLine<S>>(S(0.5)));
    } catch (const InvalidParameter& e) {
      return e.key();
    }
    return std::string("none");
  };
  PurePursuitParams<S> p;
  p.max_lookahead_distance = S(0.05);  // below L_min
  EXPECT_EQ(key_of(p), "controller.pure_pursuit.max_lookahead_distance");
  p = {};
  p.path_samples = 129;
  EXPECT_EQ(key_of(p), "controller.pure_pursuit.path_samples");
  p = {};
  p.rotate_min_angle = S(4);
  EXPECT_EQ(key_of(p), "controller.pure_pursuit.rotate_min_angle");
  p = {};
  p.lookahead_time = S(-1);
  EXPECT_EQ(key_of(p), "controller.pure_pursuit.lookahead_time");
}

// ---------------------------------------------------------------------------
// Closed loop: the four paper scenarios and circular_mismatch.

TEST(PurePursuitClosedLoop, ConvergesOnThePaperScenarios) {
  struct PursuitExpected {
    const char* name;
    double check_time;   // [s] where the error is checked
    double final_error;  // [m] there
  };
  // Converged: the error is a small fraction of the start's offset (1 m on
  // linear and rectangular, 1.5 m on the circles) and of the lookahead.
  // The rectangle is checked 4.5 s after its last corner, before the
  // approach slow-down starts (0.6 m before the end, which the reference
  // reaches at full speed when the run ends: pure pursuit slows down there
  // by design and ends 0.19 m behind).
  constexpr PursuitExpected kPursuitExpected[] = {{"linear", 19.99, 1e-3},     {"sinusoidal", 29.99, 0.01},
                                                  {"rectangular", 26.5, 0.02}, {"circular", 39.99, 1e-3},
                                                  {"circular_mismatch", 39.99, 0.02}};
  for (const PursuitExpected& ex : kPursuitExpected) {
    for (const bool use_float : {false, true}) {
      const ScenarioConfig config = paper_scenario(ex.name);
      const std::size_t row = std::size_t(std::llround(ex.check_time / config.control_period));
      Metrics m;
      double err = 0, e_theta = 0;
      const auto check = [&](auto& run) {
        EXPECT_EQ(run.simulation().run(), 0) << ex.name;
        const auto& r = run.simulation().log().at(row);
        err = std::hypot(double(r.e_x), double(r.e_y));
        e_theta = double(r.e_theta);
        m = run.simulation().metrics();
      };
      if (use_float) {
        ScenarioRun<float> run(config, "pure-pursuit");
        check(run);
      } else {
        ScenarioRun<double> run(config, "pure-pursuit");
        check(run);
      }
      std::printf("%-18s %s error at %.2f s %.3e m, steady RMS %.3e m, IAE %.4f m s, max |tau| %.3f N m\n", ex.name,
                  use_float ? "float " : "double", ex.check_time, err, m.position_steady_rms, m.position_iae,
                  m.torque_max);
      EXPECT_LT(err, ex.final_error) << ex.name;
      EXPECT_LT(std::abs(e_theta), 0.05) << ex.name;
      EXPECT_LE(m.torque_max, config.controller.backstepping.wheel_pd.torque_max + 1e-6) << ex.name;
    }
  }
}

// Lost measurements fault pure pursuit's steps, which leave its clock where it was; the caller's time
// goes on. Its window must follow the reference's time (issue 28: it trailed the path by every lost
// period, 15-18 cm off after 5 % dropout, and never recovered after a blackout): after a blackout with
// the watchdog it tracks again as closely as without one, and under 5 % dropout it stays on schedule.
TEST(PurePursuitClosedLoop, ItsPathWindowFollowsTheReferencesTimeThroughLostMeasurements) {
  for (const bool use_float : {false, true}) {
    ScenarioConfig s = paper_scenario("linear");
    s.initial_pose << 0, 0, EIGEN_PI / 4;
    s.duration = 12;
    s.sensors.blackout << 5, 5.5;
    s.controller.watchdog_timeout = 0.1;
    ScenarioConfig c = paper_scenario("circular");
    c.sensors.dropout = 0.05;
    c.sensors.seed = 7;
    double blackout_error = 0, dropout_error = 0;
    const auto final_error = [](auto& run) {
      run.simulation().run();
      const auto& r = run.simulation().log().back();
      return std::hypot(double(r.x_r - r.x), double(r.y_r - r.y));  // the true error to where the path is now
    };
    if (use_float) {
      ScenarioRun<float> b(s, "pure-pursuit"), d(c, "pure-pursuit");
      blackout_error = final_error(b), dropout_error = final_error(d);
    } else {
      ScenarioRun<double> b(s, "pure-pursuit"), d(c, "pure-pursuit");
      blackout_error = final_error(b), dropout_error = final_error(d);
    }
    // 0.5 s behind at 0.5 m/s was 0.25 m; tracking again means the converged figure of the test above.
    EXPECT_LT(blackout_error, 0.01) << (use_float ? "float" : "double");
    // 5 % of 40 s is 2 s of lost periods, 1 m behind at 0.5 m/s if the clock trailed them.
    EXPECT_LT(dropout_error, 0.02) << (use_float ? "float" : "double");
  }
}

}  // namespace
}  // namespace backstep
