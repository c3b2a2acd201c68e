// The steady window's position metrics (the last 20 % of a run): the max
// that a sweep's success criterion reads, next to the RMS it sits beside.
#include "test_support.hpp"

#include <cmath>

#include "backstep/metrics.hpp"

namespace backstep {
namespace {

template <class Scalar>
class SteadyWindow : public ::testing::Test {};
TYPED_TEST_SUITE(SteadyWindow, test::Scalars);

template <class Scalar>
MetricsSample<Scalar> sample(double t, double e_x, double e_y) {
  MetricsSample<Scalar> s{};
  s.t = Scalar(t);
  s.e_x = Scalar(e_x);
  s.e_y = Scalar(e_y);
  return s;
}

// 100 periods of 0.1 s (10 s): the window starts at t = 8 s (sample 80).
// A large error before it, a spike inside it; the max is the spike's
// Euclidean norm, the RMS that of all window samples.
TYPED_TEST(SteadyWindow, MaxIsTheLargestErrorInTheLastFifthOnly) {
  using S = TypeParam;
  const double tol = std::is_same<S, float>::value ? 1e-6 : 1e-14;
  MetricsAccumulator<S> acc(0.1, 10.0);
  double sum_sq = 0;
  int n = 0;
  for (int k = 0; k < 100; ++k) {
    const double t = 0.1 * k;
    double e_x = 0.001, e_y = -0.002;  // |e| = 2.236e-3 in the window
    if (k == 79) e_x = 5.0;            // the last sample before the window: not counted
    if (k == 90) e_x = -0.03, e_y = 0.04;  // inside: |e| = 0.05, sign-independent
    acc.add(sample<S>(t, e_x, e_y));
    if (k >= 80) sum_sq += e_x * e_x + e_y * e_y, ++n;
  }
  const Metrics m = acc.result();
  EXPECT_NEAR(m.position_steady_max, 0.05, tol);
  EXPECT_NEAR(m.position_steady_rms, std::sqrt(sum_sq / n), tol);
  EXPECT_NEAR(m.position_max, std::hypot(5.0, 0.002), tol);  // the sample before the window
  EXPECT_LE(m.position_steady_rms, m.position_steady_max);
}

// The window's first sample (t = 0.8 × duration exactly) counts, as for the RMS.
TYPED_TEST(SteadyWindow, FirstSampleOfTheWindowCounts) {
  using S = TypeParam;
  MetricsAccumulator<S> acc(0.1, 10.0);
  for (int k = 0; k < 100; ++k) acc.add(sample<S>(0.1 * k, k == 80 ? 0.7 : 0.0, 0.0));
  const Metrics m = acc.result();
  EXPECT_NEAR(m.position_steady_max, 0.7, 1e-6);
  EXPECT_NEAR(m.position_steady_rms, 0.7 / std::sqrt(20.0), 1e-6);
}

TYPED_TEST(SteadyWindow, NoSamplesNoMax) {
  MetricsAccumulator<TypeParam> acc(0.1, 10.0);
  EXPECT_EQ(acc.result().position_steady_max, 0.0);
}

}  // namespace
}  // namespace backstep
