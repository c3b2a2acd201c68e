#include "test_support.hpp"

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

template <class Scalar>
class ClosedLoop : public ::testing::Test {};
TYPED_TEST_SUITE(ClosedLoop, test::Scalars);

struct Expected {
  const char* name;
  double final_position_error;  // [m] at the end of the run
  double steady_rms;            // [m] over the last 20 %
  double reach_time;            // [s]
};

// Measured with the fixed-gain controller in double: final errors 1.2e-10,
// 9.9e-4 (the sinusoid's curvature keeps a small lag), 4.6e-4, 1.1e-4 m;
// steady RMS 2.4e-9, 8.7e-4, 0.045, 1.1e-4 m; reach times 1.96, 0.63, 23.4
// (the last corner), 2.53 s. The bounds are about 2× those (the README's
// figures themselves are held to their printed digits by test_readme_figures).
// Float's round-off floor is near 5e-5 m.
constexpr Expected kExpected[] = {
    {"linear", 2.5e-10, 5e-9, 2.5},
    {"sinusoidal", 2e-3, 2e-3, 1.3},
    {"rectangular", 1e-3, 0.1, 26.0},  // corners are heading jumps: the last one falls in the steady window
    {"circular", 2.5e-4, 2.5e-4, 3.5},
};

TYPED_TEST(ClosedLoop, FixedGainsConvergeOnThePaperScenarios) {
  using S = TypeParam;
  const double floor = std::is_same<S, float>::value ? 1e-4 : 0.0;
  for (const Expected& ex : kExpected) {
    const ScenarioConfig config = paper_scenario(ex.name);
    ScenarioRun<S> run(config, "fixed");
    EXPECT_EQ(run.simulation().run(), 0) << ex.name;
    const auto& last = run.simulation().log().back();
    const double final_err = std::hypot(double(last.e_x), double(last.e_y));
    const Metrics m = run.simulation().metrics();
    std::printf("%-12s final %.3e m, steady RMS %.3e m, reach %.2f s, IAE %.4f m s, max |tau| %.3f N m\n", ex.name,
                final_err, m.position_steady_rms, m.reach_time, m.position_iae, m.torque_max);
    EXPECT_LT(final_err, std::max(ex.final_position_error, floor)) << ex.name;
    EXPECT_LT(m.position_steady_rms, std::max(ex.steady_rms, floor)) << ex.name;
    EXPECT_LT(m.reach_time, ex.reach_time) << ex.name;
    EXPECT_LT(std::abs(double(last.e_theta)), 0.01) << ex.name;
    EXPECT_LE(m.torque_max, config.controller.backstepping.wheel_pd.torque_max + 1e-9) << ex.name;
  }
}

TEST(ClosedLoop, FloatTracksDouble) {
  for (const char* name : {"linear", "circular"}) {
    ScenarioRun<double> d(paper_scenario(name));
    ScenarioRun<float> f(paper_scenario(name));
    d.simulation().run();
    f.simulation().run();
    const double iae_d = d.simulation().metrics().position_iae, iae_f = f.simulation().metrics().position_iae;
    EXPECT_NEAR(iae_f / iae_d, 1.0, 1e-3) << name;
  }
}

// Simulation::metrics() is the metrics of its own log: recomputed here from
// the rows by the definitions (rectangle rule over T, the 5 cm reach band,
// the last 20 % of the run, the saturation bit of each row's status), with
// the error of the true pose against the reference: pose noise makes the
// controller's own e_x, e_y differ, and the metrics must not use those.
TEST(ClosedLoop, MetricsAreThoseOfTheLog) {
  ScenarioConfig s = paper_scenario("rectangular");
  s.controller.backstepping.wheel_pd.torque_max = 4;  // some rows saturate
  s.sensors.pose_noise << 0.01, 0.01, 0.0;
  ScenarioRun<double> run(s, "fixed");
  run.simulation().run();
  const auto& log = run.simulation().log();
  const double T = s.control_period, duration = T * double(log.size());
  double iae = 0, ise = 0, steady = 0, effort = 0, last_above = -1;
  long steady_n = 0, saturated = 0;
  double measured_differs = 0;
  for (const auto& r : log) {
    const double e = std::hypot(r.x_r - r.x, r.y_r - r.y);  // |e_pos| of the true pose (any frame)
    measured_differs = std::max(measured_differs, std::abs(e - std::hypot(r.e_x, r.e_y)));
    iae += e * T;
    ise += e * e * T;
    if (r.t >= 0.8 * duration - 1e-9) steady += e * e, ++steady_n;
    if (e >= 0.05) last_above = r.t;
    effort += (r.tau_r * r.tau_r + r.tau_l * r.tau_l) * T;
    saturated += has(static_cast<Status>(unsigned(r.status)), Status::torque_saturated);
  }
  const Metrics m = run.simulation().metrics();
  EXPECT_NEAR(m.position_iae, iae, 1e-12 * iae);
  EXPECT_NEAR(m.position_ise, ise, 1e-12 * ise);
  EXPECT_NEAR(m.position_steady_rms, std::sqrt(steady / double(steady_n)), 1e-12);
  EXPECT_EQ(steady_n, long(log.size()) / 5);
  EXPECT_NEAR(m.reach_time, last_above + T, 1e-9);
  EXPECT_EQ(m.reach_threshold, 0.05);
  EXPECT_NEAR(m.effort, effort, 1e-12 * effort);
  EXPECT_GT(saturated, 0);
  EXPECT_GT(measured_differs, 1e-3);  // the controller's error is not the true one here
  EXPECT_EQ(m.saturated_fraction, double(saturated) / double(log.size()));
}

TEST(ClosedLoop, LogRowsAreTheContract) {
  ScenarioRun<double> run(paper_scenario("linear"));
  run.simulation().run();
  const auto& log = run.simulation().log();
  ASSERT_EQ(log.size(), 2000u);  // 20 s / 0.01 s
  EXPECT_EQ(log[0].t, 0.0);
  EXPECT_NEAR(log[1999].t, 19.99, 1e-12);
  // Row k: state measured at t_k; the first row is the initial state.
  EXPECT_EQ(log[0].y, 1.0);
  EXPECT_EQ(log[0].k_y, 55.0);
  for (const auto& r : log) {
    EXPECT_NEAR(r.e_v, r.v_c - r.v, 1e-12);
    EXPECT_LE(std::abs(r.v_c), 1.5 + 1e-12);
  }
}

TEST(ClosedLoop, SameScenarioGivesBitIdenticalLogs) {
  ScenarioRun<double> a(paper_scenario("sinusoidal")), b(paper_scenario("sinusoidal"));
  a.simulation().run();
  b.simulation().run();
  ASSERT_EQ(a.simulation().log().size(), b.simulation().log().size());
  EXPECT_EQ(0, std::memcmp(a.simulation().log().data(), b.simulation().log().data(),
                           a.simulation().log().size() * sizeof(LogRow<double>)));
  // reset() reproduces the run too.
  std::vector<LogRow<double>> first = a.simulation().log();
  a.simulation().reset();
  a.simulation().run();
  EXPECT_EQ(0, std::memcmp(first.data(), a.simulation().log().data(), first.size() * sizeof(LogRow<double>)));
}

}  // namespace
}  // namespace backstep
