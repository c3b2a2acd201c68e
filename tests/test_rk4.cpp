#include "test_support.hpp"

#include "backstep/plant.hpp"
#include "backstep/rk4.hpp"

namespace backstep {
namespace {

// ẏ = A y with a rotation-plus-decay A: exact solution known.
TEST(Rk4, FourthOrderOnALinearSystem) {
  using V2 = Vec2<double>;
  Mat2<double> A;
  A << -0.3, 2.0, -2.0, -0.3;
  const auto f = [&](double, const V2& y) { return V2(A * y); };
  const V2 y0(1.0, 0.5);
  const double T = 2.0;
  // Exact: e^{−0.3 t} rotation by −2t.
  const double c = std::cos(2 * T), s = std::sin(2 * T), d = std::exp(-0.3 * T);
  const V2 exact(d * (c * y0[0] + s * y0[1]), d * (-s * y0[0] + c * y0[1]));
  double prev = 0;
  for (int n : {10, 20, 40, 80}) {
    const double err = (rk4_integrate(f, 0.0, y0, T, n) - exact).norm();
    if (prev > 0) {
      const double ratio = prev / err;
      EXPECT_GT(ratio, 14.5) << n;
      EXPECT_LT(ratio, 17.5) << n;
    }
    prev = err;
  }
}

// The same on the robot plant (nonlinear), against a very fine reference.
TEST(Rk4, FourthOrderOnThePlant) {
  PlantParams<double> pp;
  pp.friction.viscous = 0.05;
  pp.disturbance.amplitude = Vec2<double>(0.5, 0.5);
  pp.disturbance.frequency = 2.0;
  const Plant<double> plant(pp);
  PlantState<double> s0;
  s0 << 0, 0, 0.3, 0.8, 2.5;
  const Vec2<double> tau(1.5, -0.7);
  const auto f = [&](double t, const PlantState<double>& s) { return plant.derivative(t, s, tau); };
  const double T = 1.0;
  const PlantState<double> ref = rk4_integrate(f, 0.0, s0, T, 4096);
  double prev = 0;
  for (int n : {8, 16, 32, 64}) {
    const double err = (rk4_integrate(f, 0.0, s0, T, n) - ref).norm();
    if (prev > 0) {
      const double ratio = prev / err;
      std::printf("plant RK4 n=%d error %.3e ratio %.2f\n", n, err, ratio);
      EXPECT_GT(ratio, 14.0) << n;
      EXPECT_LT(ratio, 18.0) << n;
    }
    prev = err;
  }
}

TEST(Rk4, WorksForFloat) {
  using V2 = Vec2<float>;
  const auto f = [](float, const V2& y) { return V2(-y); };
  const V2 y = rk4_integrate(f, 0.0f, V2(1.0f, 2.0f), 1.0f, 20);
  EXPECT_NEAR(y[0], std::exp(-1.0f), 1e-6f);
  EXPECT_NEAR(y[1], 2 * std::exp(-1.0f), 1e-6f);
}

}  // namespace
}  // namespace backstep

namespace backstep {
namespace {

// Plant::step is classical RK4 with its trigonometry shared across stages:
// it agrees with the generic integrator to round-off, over a whole run.
TEST(Rk4, PlantStepIsTheGenericRk4) {
  PlantParams<double> pp;
  pp.friction.viscous = 0.05;
  pp.disturbance.amplitude = Vec2<double>(0.5, 0.3);
  pp.disturbance.frequency = 1.0;
  const Plant<double> plant(pp);
  PlantState<double> a, b;
  a << 0.1, -0.2, 3.0, 0.8, 4.0;  // fast turn near the ±π wrap
  b = a;
  for (int k = 0; k < 1000; ++k) {
    const Vec2<double> tau(std::sin(0.01 * k), std::cos(0.013 * k));
    const double t = 0.01 * k;
    ASSERT_EQ(plant.step(a, tau, t, 0.01, 10), Status::ok);
    const auto f = [&](double tt, const PlantState<double>& s) { return plant.derivative(tt, s, tau); };
    b = rk4_integrate(f, t, b, 0.01, 10);
    b[2] = wrap_angle(b[2]);
  }
  const PlantState<double> d = a - b;
  EXPECT_LT(std::abs(d[0]) + std::abs(d[1]) + std::abs(wrap_angle(d[2])) + std::abs(d[3]) + std::abs(d[4]), 1e-10);
}

}  // namespace
}  // namespace backstep
