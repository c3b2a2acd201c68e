// The plant's motors and extra disturbances (backstep/plant.hpp): the lag's
// exact first-order response, the torque–speed limit, torque noise held per
// period, the torque step's window, fourth order with the lag, the wheel
// angle change, and the ideal path untouched.
#include <gtest/gtest.h>

#include <cmath>

#include "backstep/plant.hpp"
#include "test_support.hpp"

namespace backstep {
namespace {

template <class T>
class Actuator : public ::testing::Test {};
TYPED_TEST_SUITE(Actuator, test::Scalars);

constexpr double kPlantPeriod = 0.01;

TYPED_TEST(Actuator, LagFollowsTheFirstOrderResponse) {
  using S = TypeParam;
  PlantParams<S> p;
  p.actuator.time_constant = S(0.05);
  const Plant<S> plant(p);
  const double Ta = 0.05, tau = 1.0;
  const double R = double(p.robot.wheel_radius);
  const double Mv = double(plant.dynamics().mass_matrix()(0, 0));
  PlantState<S> x = PlantState<S>::Zero();
  ActuatorState<S> a;
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-11;
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(plant.step(x, a, Vec2<S>(S(tau), S(tau)), S(k * kPlantPeriod), S(kPlantPeriod), 10), Status::ok);
    const double t = (k + 1) * kPlantPeriod;
    // τ_a(t) = τ_c (1 − e^{−t/T_a}); straight line: M_v v̇ = 2 τ_a / R.
    EXPECT_NEAR(double(a.torque[0]), tau * (1 - std::exp(-t / Ta)), tol) << t;
    const double v = 2 * tau / (R * Mv) * (t - Ta * (1 - std::exp(-t / Ta)));
    const double v_tol = std::is_same<S, float>::value ? 1e-5 : 1e-9;
    EXPECT_NEAR(double(x[3]), v, v_tol) << t;
    EXPECT_NEAR(double(x[4]), 0.0, 1e-12);
  }
}

TYPED_TEST(Actuator, TorqueSpeedLimitFollowsTheMotorLine) {
  using S = TypeParam;
  ActuatorParams<S> m;
  m.stall_torque = S(6);
  m.no_load_speed = S(20);
  EXPECT_NEAR(double(m.limit(S(10), S(10))), 3.0, 1e-6);   // driving at half speed: half the stall torque
  EXPECT_NEAR(double(m.limit(S(-10), S(-10))), -3.0, 1e-6);
  EXPECT_NEAR(double(m.limit(S(-10), S(10))), -6.0, 1e-6);  // braking: the full stall torque
  EXPECT_EQ(m.limit(S(2), S(5)), S(2));                      // within the line: as asked
  EXPECT_EQ(m.limit(S(5), S(25)), S(0));                     // beyond the no-load speed: nothing
  // Driven hard for a long time, the robot approaches R φ̇₀ from below.
  PlantParams<S> p;
  p.actuator = m;
  const Plant<S> plant(p);
  PlantState<S> x = PlantState<S>::Zero();
  ActuatorState<S> a;
  const double top = double(p.robot.wheel_radius) * 20;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(plant.step(x, a, Vec2<S>(S(10), S(10)), S(k * kPlantPeriod), S(kPlantPeriod), 10), Status::ok);
    ASSERT_LE(double(x[3]), top * (1 + 1e-6));
  }
  EXPECT_GT(double(x[3]), 0.99 * top);
}

TYPED_TEST(Actuator, TorqueNoiseIsHeldPerPeriodAndReproducible) {
  using S = TypeParam;
  PlantParams<S> noisy;
  noisy.disturbance.noise = Vec2<S>(S(0.5), S(0.3));
  noisy.disturbance.noise_seed = 9;
  const Plant<S> plant(noisy), ideal{PlantParams<S>{}};
  PlantState<S> x, y;
  x << S(0), S(0), S(0.3), S(0.4), S(0.2);
  y = x;
  const Vec2<S> command(S(1.0), S(0.5));
  Vec2<double> sum = Vec2<double>::Zero(), sum2 = Vec2<double>::Zero();
  for (std::uint64_t k = 0; k < 2000; ++k) {
    const S t = S(double(k) * kPlantPeriod);
    ActuatorState<S> a{command}, b{command};
    const Vec2<S> n = noisy.disturbance.noise_at(k);
    ASSERT_EQ(plant.step(x, a, command, t, S(kPlantPeriod), 10), Status::ok);
    ASSERT_EQ(ideal.step(y, b, Vec2<S>(command + n), t, S(kPlantPeriod), 10), Status::ok);
    ASSERT_EQ(x, y) << k;  // the same as the command plus period k's sample, held
    sum += n.template cast<double>();
    sum2 += n.template cast<double>().cwiseAbs2();
  }
  EXPECT_NEAR(std::sqrt(sum2[0] / 2000), 0.5, 0.05);
  EXPECT_NEAR(std::sqrt(sum2[1] / 2000), 0.3, 0.03);
  EXPECT_EQ(noisy.disturbance.noise_at(17), noisy.disturbance.noise_at(17));
  TorqueDisturbance<S> other = noisy.disturbance;
  other.noise_seed = 10;
  EXPECT_NE(other.noise_at(17), noisy.disturbance.noise_at(17));
}

TYPED_TEST(Actuator, TorqueStepActsOnlyInItsWindow) {
  using S = TypeParam;
  PlantParams<S> pushed, biased;
  pushed.disturbance.step_time = S(0.1);
  pushed.disturbance.step_duration = S(0.2);
  pushed.disturbance.step_torque = Vec2<S>(S(2), S(-1));
  biased.disturbance.bias = pushed.disturbance.step_torque;
  const Plant<S> push(pushed), bias(biased), none{PlantParams<S>{}};
  PlantState<S> start;
  start << S(1), S(2), S(0.5), S(0.3), S(0.1);
  const Vec2<S> tau(S(0.5), S(0.4));
  const auto one = [&](const Plant<S>& p, double t) {
    PlantState<S> x = start;
    EXPECT_EQ(p.step(x, tau, S(t), S(kPlantPeriod), 10), Status::ok);
    return x;
  };
  const double tol = std::is_same<S, float>::value ? 1e-6 : 1e-14;
  EXPECT_LE((one(push, 0.15) - one(bias, 0.15)).cwiseAbs().maxCoeff(), tol);  // inside: the step as a bias
  EXPECT_LE((one(push, 0.05) - one(none, 0.05)).cwiseAbs().maxCoeff(), tol);  // before
  EXPECT_LE((one(push, 0.35) - one(none, 0.35)).cwiseAbs().maxCoeff(), tol);  // after
  EXPECT_GT((one(push, 0.15) - one(none, 0.15)).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(ActuatorOrder, LaggedIntegrationIsFourthOrder) {
  PlantParams<double> p;
  p.actuator.time_constant = 0.02;
  p.disturbance.amplitude = Vec2<double>(0.5, 0.3);
  p.disturbance.frequency = 3;
  const Plant<double> plant(p);
  const auto run = [&](int substeps) {
    PlantState<double> x;
    x << 0, 0, 0.2, 0.3, 0.5;
    ActuatorState<double> a{Vec2<double>(-1, 2)};
    for (int k = 0; k < 20; ++k) plant.step(x, a, Vec2<double>(3, -2), k * 0.05, 0.05, substeps);
    return x;
  };
  const PlantState<double> ref = run(256);
  const double e1 = (run(2) - ref).norm(), e2 = (run(4) - ref).norm(), e3 = (run(8) - ref).norm();
  EXPECT_GT(e1 / e2, 12.0);
  EXPECT_LT(e1 / e2, 20.0);
  EXPECT_GT(e2 / e3, 12.0);
  EXPECT_LT(e2 / e3, 20.0);
}

TYPED_TEST(Actuator, WheelAngleChangeIsTheRolledDistance) {
  using S = TypeParam;
  const Plant<S> plant{PlantParams<S>{}};
  const RobotParams<S> r;
  const double tol = std::is_same<S, float>::value ? 1e-6 : 1e-13;
  // Straight at v (no torque, no friction: v stays): each wheel turns v T / R.
  PlantState<S> x;
  x << S(0), S(0), S(0), S(0.8), S(0);
  ActuatorState<S> a;
  PlantStepInfo<S> info;
  ASSERT_EQ(plant.step(x, a, Vec2<S>::Zero(), S(0), S(kPlantPeriod), 10, &info), Status::ok);
  EXPECT_NEAR(double(info.wheel_angle_change[0]), 0.8 * kPlantPeriod / double(r.wheel_radius), tol);
  EXPECT_NEAR(double(info.wheel_angle_change[1]), 0.8 * kPlantPeriod / double(r.wheel_radius), tol);
  // Turning on the spot at ω (the centre of mass on the axle, so no
  // Coriolis push): the wheels turn ±L ω T / R.
  PlantParams<S> centred;
  centred.robot.com_offset = S(0);
  const Plant<S> spinner(centred);
  x << S(0), S(0), S(0), S(0), S(1.5);
  ASSERT_EQ(spinner.step(x, a, Vec2<S>::Zero(), S(0), S(kPlantPeriod), 10, &info), Status::ok);
  const double turn = double(r.half_track) * double(x[4]) * kPlantPeriod / double(r.wheel_radius);  // ω unchanged: no torque
  EXPECT_NEAR(double(info.wheel_angle_change[0]), turn, tol);
  EXPECT_NEAR(double(info.wheel_angle_change[1]), -turn, tol);
}

TYPED_TEST(Actuator, IdealMotorsLeaveThePlainStepAsItWas) {
  using S = TypeParam;
  PlantParams<S> p;
  p.disturbance.bias = Vec2<S>(S(0.3), S(-0.2));
  p.disturbance.amplitude = Vec2<S>(S(0.5), S(0.5));
  p.disturbance.frequency = S(0.5);
  const Plant<S> plant(p);
  PlantState<S> x, y;
  x << S(1), S(-1), S(2.5), S(0.4), S(-0.3);
  y = x;
  for (int k = 0; k < 100; ++k) {
    ActuatorState<S> a;
    PlantStepInfo<S> info;
    const Vec2<S> tau(S(std::sin(k)), S(std::cos(k)));
    ASSERT_EQ(plant.step(x, tau, S(k * kPlantPeriod), S(kPlantPeriod), 10), Status::ok);
    ASSERT_EQ(plant.step(y, a, tau, S(k * kPlantPeriod), S(kPlantPeriod), 10, &info), Status::ok);
    ASSERT_EQ(x, y);  // bit for bit
    EXPECT_EQ(info.applied_torque, tau);
    EXPECT_EQ(a.torque, tau);
  }
}

TEST(ActuatorValidation, NamesTheKey) {
  ActuatorParams<double> a;
  a.time_constant = -1;
  EXPECT_STREQ(a.validate().key, "plant.actuator.time_constant");
  a = {};
  a.stall_torque = 0;
  EXPECT_STREQ(a.validate().key, "plant.actuator.stall_torque");
  a = {};
  a.no_load_speed = std::nan("");
  EXPECT_STREQ(a.validate().key, "plant.actuator.no_load_speed");
  TorqueDisturbance<double> d;
  d.noise[1] = -0.1;
  EXPECT_STREQ(d.validate().key, "plant.disturbance.noise[1]");
  d = {};
  d.step_duration = -1;
  EXPECT_STREQ(d.validate().key, "plant.disturbance.step_duration");
}

}  // namespace
}  // namespace backstep
