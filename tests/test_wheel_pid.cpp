// The wheel loop's integral action (controller.wheel_pd.ki, issue 28):
// K_I = 0 is the PD loop; with K_I a constant load leaves no steady wheel
// speed error; conditional integration never winds up at the loop's own
// torque limit (either wheel, curvature keeping or not) nor where a caller
// clips the torque further (limited(), the traction limits), and it still
// integrates an error that unwinds a clipped torque.
#include "test_support.hpp"

#include "backstep/scenario.hpp"
#include "backstep/wheel_pd.hpp"

namespace backstep {
namespace {

template <class Scalar>
class WheelPid : public ::testing::Test {};
TYPED_TEST_SUITE(WheelPid, test::Scalars);

template <class S>
WheelPdParams<S> pid(S ki, S torque_max = S(10), bool keep = true) {
  WheelPdParams<S> p;
  p.ki = Vec2<S>::Constant(ki);
  p.torque_max = torque_max;
  p.curvature_keeping = keep;
  return p;
}

TYPED_TEST(WheelPid, WithoutKiItIsThePdLoop) {
  using S = TypeParam;
  WheelPdParams<S> p;  // the paper's loop: ki = 0
  ASSERT_FALSE(p.integrating());
  WheelPd<S> pd(p);
  WheelPdOutput<S> out;
  Vec2<S> last = Vec2<S>::Zero(), rate = Vec2<S>::Zero();
  const S dt = S(0.01);
  for (int k = 0; k < 50; ++k) {
    const Vec2<S> e(S(0.3) * std::sin(S(0.2) * S(k)), S(-0.1) * S(k % 7));
    pd.step(e, Vec2<S>::Zero(), dt, out);
    if (k > 0) rate = (p.derivative_filter * rate + (e - last)) / (p.derivative_filter + dt);
    last = e;
    const Vec2<S> expected = p.kp.cwiseProduct(e) + p.kd.cwiseProduct(rate);
    EXPECT_EQ(out.torque, expected) << k;  // the same operations, bit for bit
    EXPECT_EQ(out.integral, Vec2<S>::Zero());
  }
}

TYPED_TEST(WheelPid, TheIntegralIsTheSumOfTheErrorsWhileUnclipped) {
  using S = TypeParam;
  WheelPd<S> pd(pid(S(4)));
  WheelPdOutput<S> out;
  const Vec2<S> e(S(0.2), S(-0.1));
  for (int k = 1; k <= 100; ++k) {
    pd.step(e, Vec2<S>::Zero(), S(0.01), out);
    EXPECT_NEAR(double(out.integral[0]), 0.2 * 0.01 * k, 1e-5) << k;
    EXPECT_NEAR(double(out.integral[1]), -0.1 * 0.01 * k, 1e-5) << k;
  }
  // tau = K_P e + K_I (integral) (the derivative is 0 for a constant error)
  EXPECT_NEAR(double(out.torque[0]), 5 * 0.2 + 4 * 0.2, 1e-4);
  pd.reset();
  pd.step(e, Vec2<S>::Zero(), S(0.01), out);
  EXPECT_NEAR(double(out.integral[0]), 0.002, 1e-6);  // reset forgets it
}

TYPED_TEST(WheelPid, NoWindupAtItsOwnTorqueLimit) {
  using S = TypeParam;
  for (const bool keep : {true, false}) {
    WheelPd<S> pd(pid(S(50), S(1), keep));
    WheelPdOutput<S> out;
    // 2 s of an error the torque limit cannot remove: the right wheel asks for 10 N m, the left 0.1.
    const Vec2<S> e(S(2), S(0.02));
    Vec2<S> first = Vec2<S>::Zero();
    for (int k = 0; k < 200; ++k) {
      const Status st = pd.step(e, Vec2<S>::Zero(), S(0.01), out);
      ASSERT_TRUE(has(st, Status::torque_saturated)) << k;
      if (k == 0) first = out.integral;
      // The clipped right wheel never integrates; the left one only while its torque reaches it as asked.
      EXPECT_EQ(out.integral[0], first[0]) << keep << " " << k;
    }
    EXPECT_EQ(first[0], S(0));
    if (keep) {
      EXPECT_EQ(out.integral[1], S(0)) << "curvature keeping scales (clips) the left wheel too";
    } else {
      // Unclipped it integrates, until its own torque K_P e + K_I I reaches the limit: I = (1 - 0.1) / 50,
      // within one period's e dt.
      EXPECT_NEAR(double(out.integral[1]), 0.9 / 50, 0.02 * 0.01 + 1e-6);
    }
    // The error reverses: the torque follows at once (a wound-up integral of 2 rad x 50 would hold it
    // at +1 N m for seconds).
    pd.step(Vec2<S>(S(-0.1), S(0)), Vec2<S>::Zero(), S(0.01), out);
    EXPECT_LT(out.torque[0], S(0)) << keep;
  }
}

TYPED_TEST(WheelPid, AnErrorThatUnwindsAClippedTorqueIsIntegrated) {
  using S = TypeParam;
  WheelPd<S> pd(pid(S(50), S(1)));
  WheelPdOutput<S> out;
  for (int k = 0; k < 20; ++k) pd.step(Vec2<S>(S(0.01), S(0.01)), Vec2<S>::Zero(), S(0.01), out);
  const Vec2<S> wound = out.integral;  // 20 unclipped periods
  ASSERT_GT(wound[0], S(0));
  // A large negative error: clipped at -1 N m, and the error (negative) winds further: held.
  pd.step(Vec2<S>(S(-2), S(-2)), Vec2<S>::Zero(), S(0.01), out);
  EXPECT_EQ(out.integral, wound);
  // Clipped while its error unwinds it: the right wheel's integral holds +0.5 N m, then its error turns
  // slightly negative while the left wheel saturates and curvature keeping scales (clips) both. The
  // right wheel's period is kept (it unwinds), the left one's held.
  WheelPd<S> pair(pid(S(50), S(1)));
  for (int k = 0; k < 100; ++k) pair.step(Vec2<S>(S(0.01), S(0)), Vec2<S>::Zero(), S(0.01), out);
  const Vec2<S> before = out.integral;
  const Status st = pair.step(Vec2<S>(S(-0.001), S(2)), Vec2<S>::Zero(), S(0.01), out);
  ASSERT_TRUE(has(st, Status::torque_saturated));
  ASSERT_GT(out.torque[0], S(0));
  EXPECT_NEAR(double(out.integral[0]), double(before[0]) - 0.001 * 0.01, 1e-7);
  EXPECT_EQ(out.integral[1], before[1]);
}

TYPED_TEST(WheelPid, NoWindupWhereTheCallerClipsTheTorque) {
  using S = TypeParam;
  WheelPd<S> pd(pid(S(50)));
  WheelPdOutput<S> out;
  pd.step(Vec2<S>(S(0.1), S(0.1)), Vec2<S>::Zero(), S(0.01), out);
  const Vec2<S> before = out.integral;
  pd.step(Vec2<S>(S(0.1), S(-0.1)), Vec2<S>::Zero(), S(0.01), out);
  const Vec2<S> given = out.torque;
  // The traction limits let half of each torque through: both wheels wind further, both are held.
  pd.limited(given, given / S(2));
  pd.step(Vec2<S>::Zero(), Vec2<S>::Zero(), S(0.01), out);  // e = 0: the integral as kept
  EXPECT_EQ(out.integral, before);
  // What the caller did not clip integrates as usual.
  WheelPd<S> free(pid(S(50)));
  free.step(Vec2<S>(S(0.1), S(0.1)), Vec2<S>::Zero(), S(0.01), out);
  free.step(Vec2<S>(S(0.1), S(-0.1)), Vec2<S>::Zero(), S(0.01), out);
  free.limited(out.torque, out.torque);
  EXPECT_NEAR(double(out.integral[0]), 0.002, 1e-6);
}

TYPED_TEST(WheelPid, ANegativeKiNamesItsKey) {
  using S = TypeParam;
  WheelPdParams<S> p;
  p.ki = Vec2<S>(S(1), S(-1));
  EXPECT_STREQ(p.validate().key, "controller.wheel_pd.ki[1]");
  EXPECT_THROW(WheelPd<S>{p}, InvalidParameter);
}

// On the plant: a constant load torque of 1 N m on each wheel (plant.disturbance.bias), the paper's
// line. The PD loop holds a wheel speed error of load / K_P, 0.2 rad/s; with K_I it goes to zero.
TEST(WheelPidClosedLoop, TheIntegralRejectsAConstantLoad) {
  ScenarioConfig s = paper_scenario("linear");
  s.initial_pose << 0, 0, s.trajectory.heading;  // on the line: the wheel loop's error alone
  s.plant.disturbance.bias << -1.0, -1.0;
  double steady[2] = {0, 0};
  for (int with_ki = 0; with_ki < 2; ++with_ki) {
    s.controller.backstepping.wheel_pd.ki = Vec2<double>::Constant(with_ki ? 20.0 : 0.0);
    ScenarioRun<double> run(s, "fixed");
    run.simulation().run();
    const auto& log = run.simulation().log();
    double worst = 0;
    for (std::size_t k = log.size() - 200; k < log.size(); ++k)  // the last 2 s
      worst = std::max(worst, std::abs(log[k].e_v) / s.robot.wheel_radius);  // body e_v -> wheel rad/s
    steady[with_ki] = worst;
  }
  const double expected_pd = 1.0 / s.controller.backstepping.wheel_pd.kp[0];
  EXPECT_NEAR(steady[0], expected_pd, 0.25 * expected_pd);  // the PD loop's proportional droop
  EXPECT_LT(steady[1], 0.01 * expected_pd);                  // rejected
}

}  // namespace
}  // namespace backstep
