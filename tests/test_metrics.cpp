// The comparison's metrics (metrics.hpp) against values computed by hand
// for synthetic sequences: every figure of the README and the report rests
// on these sums. T = 0.1 s and ten samples (t_k = k T), so the run lasts
// 1 s and the steady window (the last 20 %) is t ≥ 0.8: samples 8 and 9.
#include "test_support.hpp"

#include <cmath>
#include <vector>

#include "backstep/metrics.hpp"

namespace backstep {
namespace metrics_test {
namespace {

constexpr double kT = 0.1;
constexpr int kN = 10;

template <class Scalar>
class MetricsTyped : public ::testing::Test {};
TYPED_TEST_SUITE(MetricsTyped, test::Scalars);

template <class S>
MetricsSample<S> sample(int k, double e_x, double e_y, double e_theta = 0) {
  MetricsSample<S> s{};
  s.t = S(k * kT);
  s.e_x = S(e_x), s.e_y = S(e_y), s.e_theta = S(e_theta);
  return s;
}

/// The sequence with position errors `e_pos` (along e_x), default threshold.
template <class S>
Metrics position_run(const std::vector<double>& e_pos, double threshold = -1) {
  MetricsAccumulator<S> acc = threshold < 0 ? MetricsAccumulator<S>(kT, kT * double(e_pos.size()))
                                            : MetricsAccumulator<S>(kT, kT * double(e_pos.size()), threshold);
  for (std::size_t k = 0; k < e_pos.size(); ++k) acc.add(sample<S>(int(k), e_pos[k], 0));
  return acc.result();
}

/// The sample times are Scalars: 0.9 in float is 0.9 + 1.2e-8.
template <class S>
double t_tol() {
  return std::is_same<S, double>::value ? 1e-12 : 1e-7;
}

template <class S>
double tol() {
  return std::is_same<S, double>::value ? 1e-12 : 1e-6;  // float: the samples' rounding (2⁻²⁴ relative)
}

// e = (0.3, −0.4, −0.2) throughout: e_pos = 0.5 m, |e_θ| = 0.2 rad.
TYPED_TEST(MetricsTyped, ConstantErrorAndTheOtherIntegrals) {
  using S = TypeParam;
  MetricsAccumulator<S> acc(kT, kN * kT);
  for (int k = 0; k < kN; ++k) {
    MetricsSample<S> s = sample<S>(k, 0.3, -0.4, -0.2);
    s.v = S(0.5 * k * kT);             // v̇ = 0.5 m/s²
    s.omega = S(-2.0 * k * kT);        // ω̇ = −2 rad/s²
    s.omega_c = S(k % 2 ? 1.0 : 0.0);  // |Δω_c| = 1 every period
    s.tau_r = S(3), s.tau_l = S(-4);
    s.saturated = (k == 2 || k == 5);
    acc.add(s);
  }
  const Metrics m = acc.result();
  const double e = tol<S>();
  EXPECT_EQ(m.samples, kN);
  EXPECT_NEAR(m.duration, 1.0, 1e-12);
  EXPECT_NEAR(m.position_iae, 0.5 * 1.0, e);        // e_pos × duration
  EXPECT_NEAR(m.position_ise, 0.25 * 1.0, e);
  EXPECT_NEAR(m.position_rms, 0.5, e);
  EXPECT_NEAR(m.position_max, 0.5, e);
  EXPECT_NEAR(m.position_steady_rms, 0.5, e);
  EXPECT_NEAR(m.heading_iae, 0.2, e);
  EXPECT_NEAR(m.heading_ise, 0.04, e);
  EXPECT_NEAR(m.heading_rms, 0.2, e);
  EXPECT_NEAR(m.heading_max, 0.2, e);
  EXPECT_NEAR(m.heading_steady_rms, 0.2, e);
  EXPECT_TRUE(std::isnan(m.reach_time));  // never below 5 cm
  EXPECT_EQ(m.reach_threshold, 0.05);
  // Nine differences (the first sample has no predecessor), each over T.
  EXPECT_NEAR(m.linear_accel_integral, 0.25 * 9 * kT, 1e3 * e);
  EXPECT_NEAR(m.angular_accel_integral, 4.0 * 9 * kT, 1e3 * e);
  EXPECT_NEAR(m.omega_command_variation, 9.0, e);
  EXPECT_NEAR(m.effort, (9.0 + 16.0) * 1.0, 1e-9);
  EXPECT_EQ(m.torque_max, 4.0);
  EXPECT_NEAR(m.saturated_fraction, 0.2, 1e-15);
}

// e_pos = 0.1 k (k = 0…9), split over e_x < 0 and e_y > 0 (a 3-4-5 triangle).
TYPED_TEST(MetricsTyped, Ramp) {
  using S = TypeParam;
  MetricsAccumulator<S> acc(kT, kN * kT);
  for (int k = 0; k < kN; ++k) acc.add(sample<S>(k, -0.06 * k, 0.08 * k, 0.01 * k));
  const Metrics m = acc.result();
  const double e = tol<S>();
  EXPECT_NEAR(m.position_iae, kT * 0.1 * 45, e);            // Σk = 45
  EXPECT_NEAR(m.position_ise, kT * 0.01 * 285, e);          // Σk² = 285
  EXPECT_NEAR(m.position_rms, std::sqrt(0.285 / 1.0), e);
  EXPECT_NEAR(m.position_max, 0.9, e);
  EXPECT_NEAR(m.position_steady_rms, std::sqrt((0.64 + 0.81) / 2), e);  // samples 8 and 9 only
  EXPECT_NEAR(m.heading_iae, kT * 0.01 * 45, e);
  EXPECT_NEAR(m.heading_steady_rms, std::sqrt((0.0064 + 0.0081) / 2), e);
  EXPECT_TRUE(std::isnan(m.reach_time));  // below 5 cm only at k = 0, then above to the end
  EXPECT_EQ(m.saturated_fraction, 0.0);
}

// The reach time is the first sample after the last one at or above the
// threshold. Values just either side of 5 cm, and 5 cm itself (not below).
TYPED_TEST(MetricsTyped, ReachTimeAtTheThreshold) {
  using S = TypeParam;
  // Falling ramp: below from k = 9 (e = 0), last above at k = 8.
  EXPECT_NEAR(position_run<S>({0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.0}).reach_time, 0.9, t_tol<S>());
  // A step through the threshold: the last sample above is k = 2 (5.1 cm),
  // k = 4 is exactly 5 cm and counts as not below.
  const std::vector<double> step = {0.2, 0.2, 0.051, 0.049, 0.05, 0.049, 0.03, 0.02, 0.01, 0.0};
  EXPECT_NEAR(position_run<S>(step).reach_time, 0.5, t_tol<S>());
  // The same sequence against other thresholds: the threshold is what decides.
  EXPECT_NEAR(position_run<S>(step, 0.0505).reach_time, 0.3, t_tol<S>());
  EXPECT_NEAR(position_run<S>(step, 0.06).reach_time, 0.2, t_tol<S>());
  EXPECT_NEAR(position_run<S>(step, 0.005).reach_time, 0.9, t_tol<S>());  // only the final 0 is below 5 mm
}

TYPED_TEST(MetricsTyped, NeverReachingAndReachingFromTheStart) {
  using S = TypeParam;
  // Above until the final sample: never (NaN), even though it was below earlier.
  EXPECT_TRUE(std::isnan(position_run<S>({0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.2}).reach_time));
  // Never below.
  EXPECT_TRUE(std::isnan(position_run<S>(std::vector<double>(kN, 0.06)).reach_time));
  // Always below: reached at the first sample's time, which need not be 0.
  MetricsAccumulator<S> acc(kT, kN * kT);
  for (int k = 3; k < 3 + kN; ++k) acc.add(sample<S>(k, 0.01, 0.01));
  EXPECT_NEAR(acc.result().reach_time, 0.3, 1e-7);
  // A NaN error is not "below": a run that ends on one never settled.
  MetricsAccumulator<S> nan_run(kT, kN * kT);
  for (int k = 0; k < kN; ++k) nan_run.add(sample<S>(k, k == kN - 1 ? NAN : 0.0, 0));
  EXPECT_TRUE(std::isnan(nan_run.result().reach_time));
}

// The steady window starts at 0.8 × the duration given at construction,
// whatever the samples: a 2 s run of 20 samples averages samples 16…19.
TYPED_TEST(MetricsTyped, SteadyWindowIsTheLastFifth) {
  using S = TypeParam;
  MetricsAccumulator<S> acc(kT, 2.0);
  for (int k = 0; k < 20; ++k) acc.add(sample<S>(k, k < 16 ? 1.0 : 0.1 * (k - 15), 0));
  const Metrics m = acc.result();
  EXPECT_NEAR(m.position_steady_rms, std::sqrt((0.01 + 0.04 + 0.09 + 0.16) / 4), tol<S>());
  EXPECT_NEAR(m.duration, 2.0, 1e-12);
}

TYPED_TEST(MetricsTyped, SaturationOnSomeRows) {
  using S = TypeParam;
  MetricsAccumulator<S> acc(kT, 0.8);
  for (int k = 0; k < 8; ++k) {
    MetricsSample<S> s = sample<S>(k, 0, 0);
    s.saturated = (k == 0 || k == 3 || k == 7);
    s.tau_r = S(k == 3 ? -10 : 1);
    acc.add(s);
  }
  const Metrics m = acc.result();
  EXPECT_EQ(m.saturated_fraction, 3.0 / 8.0);
  EXPECT_EQ(m.torque_max, 10.0);
  EXPECT_NEAR(m.effort, kT * (7 * 1.0 + 100.0), 1e-9);
  EXPECT_EQ(m.reach_time, 0.0);  // zero error from the first sample
}

TEST(Metrics, EmptyRun) {
  const Metrics m = MetricsAccumulator<double>(kT, 1.0).result();
  EXPECT_EQ(m.samples, 0);
  EXPECT_EQ(m.position_iae, 0.0);
  EXPECT_TRUE(std::isnan(m.reach_time));
}

}  // namespace
}  // namespace metrics_test
}  // namespace backstep
