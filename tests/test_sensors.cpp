// The measurement chain (backstep/sensors.hpp): ideal by default, the delay
// exact in periods, dropout and blackout, encoder quantisation without
// drift, exact-arc odometry, noise of the configured size, reproducible.
#include <gtest/gtest.h>

#include <cmath>

#include "backstep/sensors.hpp"
#include "test_support.hpp"

namespace backstep {
namespace {

template <class T>
class Sensors : public ::testing::Test {};
TYPED_TEST_SUITE(Sensors, test::Scalars);

constexpr double kSamplePeriod = 0.01;

template <class S>
PlantState<S> state(double k) {
  PlantState<S> x;
  x << S(0.1 * k), S(-0.05 * k), S(std::sin(0.01 * k)), S(0.5 + 0.001 * k), S(0.2);
  return x;
}

TYPED_TEST(Sensors, IdealByDefaultGivesTheTruth) {
  using S = TypeParam;
  SensorParams<S> p;
  EXPECT_TRUE(p.ideal());
  SensorModel<S> m(p, S(kSamplePeriod));
  m.reset(state<S>(0));
  for (int k = 0; k < 50; ++k) EXPECT_EQ(m.measure(k, state<S>(k), Vec2<S>(S(0.01), S(0.02))), state<S>(k));
}

TYPED_TEST(Sensors, DelayIsAWholeNumberOfPeriodsExactly) {
  using S = TypeParam;
  SensorParams<S> p;
  p.delay = S(0.05);  // 5 periods
  SensorModel<S> m(p, S(kSamplePeriod));
  m.reset(state<S>(0));
  for (int k = 0; k < 40; ++k) {
    const PlantState<S> got = m.measure(k, state<S>(k), Vec2<S>::Zero());
    EXPECT_EQ(got, state<S>(std::max(0, k - 5))) << k;  // before t = delay: the first measurement
  }
  p.delay = S(0.025);
  EXPECT_STREQ(p.validate(S(kSamplePeriod)).key, "sensors.delay");
}

TYPED_TEST(Sensors, DropoutAndBlackoutLoseMeasurements) {
  using S = TypeParam;
  SensorParams<S> p;
  p.dropout = S(0.05);
  p.blackout = Vec2<S>(S(1.0), S(1.5));
  p.seed = 3;
  SensorModel<S> m(p, S(kSamplePeriod));
  m.reset(state<S>(0));
  int lost = 0, lost_outside = 0, outside = 0;
  for (int k = 0; k < 20000; ++k) {
    const bool missing = !all_finite(m.measure(k, state<S>(k), Vec2<S>::Zero()));
    const double t = k * kSamplePeriod;
    if (t >= 1.0 && t < 1.5) {
      EXPECT_TRUE(missing) << "inside the blackout at t = " << t;
    } else {
      ++outside;
      lost_outside += missing;
    }
    lost += missing;
  }
  EXPECT_GT(lost, lost_outside);
  const double rate = double(lost_outside) / outside;
  EXPECT_NEAR(rate, 0.05, 4 * std::sqrt(0.05 * 0.95 / outside));
  // Reproducible: the same seed loses the same periods, another seed others.
  SensorModel<S> again(p, S(kSamplePeriod)), other(p, S(kSamplePeriod));
  SensorParams<S> q = p;
  q.seed = 4;
  SensorModel<S> different(q, S(kSamplePeriod));
  again.reset(state<S>(0));
  different.reset(state<S>(0));
  m.reset(state<S>(0));
  int same = 0, differ = 0;
  for (int k = 0; k < 2000; ++k) {
    const bool a = all_finite(m.measure(k, state<S>(k), Vec2<S>::Zero()));
    same += a == all_finite(again.measure(k, state<S>(k), Vec2<S>::Zero()));
    differ += a != all_finite(different.measure(k, state<S>(k), Vec2<S>::Zero()));
  }
  EXPECT_EQ(same, 2000);
  EXPECT_GT(differ, 50);
  (void)other;
}

TYPED_TEST(Sensors, EncodersQuantiseWithoutDrift) {
  using S = TypeParam;
  SensorParams<S> p;
  p.feedback = Feedback::odometry;
  p.encoder_ticks_per_rev = 1024;
  SensorModel<S> m(p, S(kSamplePeriod));
  PlantState<S> x = PlantState<S>::Zero();
  m.reset(x);
  const double tick = 2 * EIGEN_PI / 1024;
  const Vec2<S> change(S(0.0321), S(0.0123));  // rad per period, not a multiple of a tick
  double measured_R = 0;
  const WheelGeometry<S> g = p.odometry_geometry;
  for (int k = 1; k <= 3000; ++k) {
    const PlantState<S> y = m.measure(k, x, change);
    // The measured velocity is the tick difference over the period.
    const Vec2<S> wheel = body_to_wheel(g, Vec2<S>(y.template tail<2>())) * S(kSamplePeriod);
    const double ticks = double(wheel[0]) / tick;
    const double tol = std::is_same<S, float>::value ? 2e-2 : 1e-6;
    EXPECT_NEAR(ticks, std::round(ticks), tol) << k;
    measured_R += double(wheel[0]);
  }
  // After 3000 periods the summed measured angle is within a tick of the true one.
  EXPECT_LE(std::abs(measured_R - 3000 * double(change[0])), tick * (1 + 1e-3));
}

// With quantised encoders the odometry integrates what the encoders report:
// each wheel's tick count floor(φ / tick) at the end of every period, the
// increment (Δticks · tick) over the period as the wheel's angle change, one
// exact arc a period. Computed here in double from the true angles; the
// odometry matches that pose, and it is measurably not the pose of the true
// (unquantised) angles.
TYPED_TEST(Sensors, OdometryIntegratesTheQuantisedEncoderIncrements) {
  using S = TypeParam;
  SensorParams<S> p;
  p.feedback = Feedback::odometry;
  p.encoder_ticks_per_rev = 64;  // coarse: under a tick a period at times
  SensorModel<S> m(p, S(kSamplePeriod));
  const WheelGeometry<double> g{double(p.odometry_geometry.wheel_radius), double(p.odometry_geometry.half_track)};
  PlantState<S> x;
  x << S(0.5), S(-1), S(0.3), S(0), S(0);
  m.reset(x);
  const double tick = 2 * EIGEN_PI / 64, T = kSamplePeriod;
  Vec3<double> ticked = x.template head<3>().template cast<double>(), exact = ticked;
  Vec2<double> angle = Vec2<double>::Zero(), counts = Vec2<double>::Zero();
  double worst = 0, apart = 0;
  for (int k = 1; k <= 1500; ++k) {
    // rad per period, varying, sometimes below a tick, the wheels unequal
    const Vec2<S> change(S(0.06 + 0.05 * std::sin(0.013 * k)), S(0.05 + 0.04 * std::cos(0.021 * k)));
    const Vec2<double> dphi = change.template cast<double>();
    angle += dphi;
    const Vec2<double> now((angle / tick).array().floor());
    ticked = integrate_arc(ticked, wheel_to_body(g, Vec2<double>((now - counts) * tick / T)), T);
    counts = now;
    exact = integrate_arc(exact, wheel_to_body(g, Vec2<double>(dphi / T)), T);
    const Vec3<double> y = m.measure(k, x, change).template head<3>().template cast<double>();
    Vec3<double> d = y - ticked;
    d[2] = wrap_angle(d[2]);
    worst = std::max(worst, d.cwiseAbs().maxCoeff());
    Vec3<double> q = exact - ticked;
    q[2] = wrap_angle(q[2]);
    apart = std::max(apart, q.cwiseAbs().maxCoeff());
  }
  // Round-off of 1500 arcs: float's ulp of the ~8 m pose is 1e-6 (8e-6 seen); double's (the same
  // operations as the model's) none.
  const double tol = std::is_same<S, float>::value ? 1e-4 : 1e-9;
  EXPECT_LE(worst, tol);
  // Quantisation moves the pose by centimetres here (a tick of the wheel is
  // R · tick = 9 mm, and the heading's error grows the position's): a test
  // of the odometry against the true angles would pass too, this one not.
  EXPECT_GT(apart, 10 * tol);
}

TYPED_TEST(Sensors, OdometryFollowsAConstantArcExactly) {
  using S = TypeParam;
  SensorParams<S> p;
  p.feedback = Feedback::odometry;
  SensorModel<S> m(p, S(kSamplePeriod));
  const WheelGeometry<S> g = p.odometry_geometry;
  const Vec2<S> nu(S(0.5), S(0.3));
  PlantState<S> x;
  x << S(1), S(2), S(0.4), nu[0], nu[1];
  m.reset(x);
  const Vec2<S> change = body_to_wheel(g, nu) * S(kSamplePeriod);
  for (int k = 1; k <= 1000; ++k) {
    x.template head<3>() = integrate_arc(Vec3<S>(x.template head<3>()), nu, S(kSamplePeriod));
    const PlantState<S> y = m.measure(k, x, change);
    const double tol = std::is_same<S, float>::value ? 2e-3 : 1e-9;
    EXPECT_NEAR(double(y[0]), double(x[0]), tol);
    EXPECT_NEAR(double(y[1]), double(x[1]), tol);
    EXPECT_NEAR(double(wrap_angle(y[2] - x[2])), 0.0, tol);
  }
}

TYPED_TEST(Sensors, NoiseHasTheConfiguredSize) {
  using S = TypeParam;
  SensorParams<S> p;
  p.pose_noise = Vec3<S>(S(0.005), S(0.002), S(0.01));
  p.velocity_noise = Vec2<S>(S(0.02), S(0.05));
  SensorModel<S> m(p, S(kSamplePeriod));
  m.reset(state<S>(0));
  Vec5<double> sum2 = Vec5<double>::Zero(), sum = Vec5<double>::Zero();
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const PlantState<S> x = state<S>(k);
    PlantState<S> d = m.measure(k, x, Vec2<S>::Zero()) - x;
    d[2] = wrap_angle(d[2]);
    sum += d.template cast<double>();
    sum2 += d.template cast<double>().cwiseAbs2();
  }
  const double sigma[5] = {0.005, 0.002, 0.01, 0.02, 0.05};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(std::sqrt(sum2[i] / n), sigma[i], 0.03 * sigma[i]) << i;  // 4+ standard errors of σ
    EXPECT_NEAR(sum[i] / n, 0.0, 4 * sigma[i] / std::sqrt(double(n))) << i;
  }
}

TEST(SensorsValidation, NamesTheKey) {
  SensorParams<double> p;
  p.dropout = 1.5;
  EXPECT_STREQ(p.validate(0.01).key, "sensors.dropout");
  p = {};
  p.pose_noise[1] = -1;
  EXPECT_STREQ(p.validate(0.01).key, "sensors.pose_noise[1]");
  p = {};
  p.encoder_ticks_per_rev = -3;
  EXPECT_STREQ(p.validate(0.01).key, "sensors.encoder_ticks_per_rev");
  p = {};
  p.blackout = Vec2<double>(-std::numeric_limits<double>::infinity(), 2.0);
  EXPECT_STREQ(p.validate(0.01).key, "sensors.blackout");
  EXPECT_THROW((SensorModel<double>(p, 0.01)), InvalidParameter);
}

}  // namespace
}  // namespace backstep
