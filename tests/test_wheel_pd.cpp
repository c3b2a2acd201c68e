#include "test_support.hpp"

#include "backstep/wheel_pd.hpp"

namespace backstep {
namespace {

template <class Scalar>
class WheelPdTest : public ::testing::Test {};
TYPED_TEST_SUITE(WheelPdTest, test::Scalars);

TYPED_TEST(WheelPdTest, ProportionalAndFilteredDerivative) {
  using S = TypeParam;
  WheelPdParams<S> p;
  p.kp = Vec2<S>(S(2), S(3));
  p.kd = Vec2<S>(S(0.5), S(0.5));
  p.derivative_filter = S(0.05);
  p.torque_max = S(100);
  WheelPd<S> pd(p);
  WheelPdOutput<S> out;
  const S dt = S(0.01);
  // First step: no history, so no derivative kick.
  EXPECT_EQ(pd.step(Vec2<S>(S(1), S(-1)), Vec2<S>::Zero(), dt, out), Status::ok);
  EXPECT_NEAR(out.torque[0], S(2), 1e-6);
  EXPECT_NEAR(out.torque[1], S(-3), 1e-6);
  // A ramp e = r t: the filtered derivative approaches r with time constant T_f.
  const S r = S(4);
  S e = S(1);
  for (int k = 0; k < 200; ++k) {
    e += r * dt;
    pd.step(Vec2<S>(e, e), Vec2<S>::Zero(), dt, out);
  }
  EXPECT_NEAR(out.error_rate[0], r, 1e-3);
  EXPECT_NEAR(out.torque[0], p.kp[0] * e + p.kd[0] * r, 1e-2);
}

TYPED_TEST(WheelPdTest, CurvatureKeepingScalesBothTorques) {
  using S = TypeParam;
  WheelPdParams<S> p;
  p.kp = Vec2<S>(S(10), S(10));
  p.kd.setZero();
  p.torque_max = S(5);
  p.curvature_keeping = true;
  WheelPd<S> keep(p);
  p.curvature_keeping = false;
  WheelPd<S> clip(p);
  WheelPdOutput<S> a, b;
  EXPECT_EQ(keep.step(Vec2<S>(S(2), S(0.5)), Vec2<S>::Zero(), S(0.01), a), Status::torque_saturated);
  EXPECT_EQ(clip.step(Vec2<S>(S(2), S(0.5)), Vec2<S>::Zero(), S(0.01), b), Status::torque_saturated);
  EXPECT_NEAR(a.torque[0], S(5), 1e-6);
  EXPECT_NEAR(a.torque[0] / a.torque[1], S(4), 1e-5);  // ratio 20 : 5 kept
  EXPECT_NEAR(b.torque[0], S(5), 1e-6);
  EXPECT_NEAR(b.torque[1], S(5), 1e-6);
}

// Found by the controller fuzzer: τ · (limit / peak) rounded to one ulp
// above the limit. Random pairs and limits, both modes: never above.
TYPED_TEST(WheelPdTest, SaturatedTorqueNeverExceedsTheLimit) {
  using S = TypeParam;
  test::Rng rng(11);
  for (int k = 0; k < 200000; ++k) {
    const S limit = S(rng.uniform(0.1, 20));
    const Vec2<S> tau(S(rng.uniform(-100, 100)), S(rng.uniform(-100, 100)));
    for (const bool keep : {true, false}) {
      bool saturated = false;
      const Vec2<S> out = saturate_torque(tau, limit, keep, &saturated);
      ASSERT_LE(out.cwiseAbs().maxCoeff(), limit) << tau.transpose() << " limit " << limit << " keep " << keep;
      ASSERT_EQ(saturated, tau.cwiseAbs().maxCoeff() > limit);
    }
  }
}

TYPED_TEST(WheelPdTest, FaultGivesZeroTorqueAndKeepsState) {
  using S = TypeParam;
  WheelPd<S> pd;
  WheelPdOutput<S> out;
  pd.step(Vec2<S>(S(1), S(1)), Vec2<S>::Zero(), S(0.01), out);
  EXPECT_EQ(pd.step(Vec2<S>(S(NAN), S(1)), Vec2<S>::Zero(), S(0.01), out), Status::fault_invalid_input);
  EXPECT_EQ(out.torque, Vec2<S>::Zero());
  EXPECT_EQ(pd.step(Vec2<S>(S(1), S(1)), Vec2<S>::Zero(), S(-1), out), Status::fault_invalid_dt);
  EXPECT_EQ(out.torque, Vec2<S>::Zero());
  // The history is the last valid step's: the same error again has zero rate.
  pd.step(Vec2<S>(S(1), S(1)), Vec2<S>::Zero(), S(0.01), out);
  EXPECT_NEAR(out.error_rate[0], S(0), 1e-6);
}

TEST(WheelPdValidation, NamesTheKey) {
  WheelPdParams<double> p;
  p.torque_max = 0;
  EXPECT_EQ(p.validate().message(), "controller.wheel_pd.torque_max = 0: expected a finite value > 0");
  p = {};
  p.kd[1] = -1;
  EXPECT_STREQ(p.validate().key, "controller.wheel_pd.kd[1]");
}

}  // namespace
}  // namespace backstep
