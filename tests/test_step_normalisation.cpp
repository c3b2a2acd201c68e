// The gain tuner's normalised step (controller.adaptive.normalisation: cost):
// the step is the plain one computed with G scaled to √2 T / ‖G‖_F and
// divided by ε² + ‖e‖², so it does not depend on the size of G (a network's
// G a fraction of the plant's moves the gains as the exact one does) and,
// for errors well above ε, not on the size of the error.
#include <gtest/gtest.h>

#include <cmath>

#include "backstep/gain_tuner.hpp"

namespace backstep {
namespace {

GainTunerParams<double> params(StepNormalisation n) {
  GainTunerParams<double> p;
  p.min_damping = 0;  // the projection would move K_θ on its own
  p.k_max = Vec3<double>(1e6, 1e6, 1e6);
  p.k_min = Vec3<double>(1e-6, 1e-6, 1e-6);
  p.normalisation = n;
  p.normalisation_scale = 0.5;
  return p;
}

Vec3<double> one_step(StepNormalisation n, const Vec3<double>& e, const Mat32<double>& G,
                      GradientForm form = GradientForm::full) {
  GainTunerParams<double> p = params(n);
  p.gradient = form;
  GainTuner<double> t(p);
  const Vec3<double> before = t.gain_vector();
  EXPECT_EQ(t.step(e, G, command_gain_sensitivity(e, 0.5), 0.01), Status::ok);
  return t.gain_vector() - before;
}

TEST(StepNormalisation, IsThePlainStepOfTheScaledSensitivityOverTheErrorsSize) {
  const double dt = 0.01;
  const Vec3<double> e(0.05, -0.12, 0.2);
  Mat32<double> G;
  G << 0.0021, 0.0003, -0.0004, 0.0001, 0.0002, 0.0017;  // a network's: smaller than T, not diagonal
  const Mat32<double> scaled = G * (std::sqrt(2.0) * dt / G.norm());
  const Vec3<double> plain = one_step(StepNormalisation::none, e, scaled);
  const Vec3<double> normalised = one_step(StepNormalisation::cost, e, G);
  const double n = 0.5 * 0.5 + e.squaredNorm();
  for (int i = 1; i < 3; ++i) EXPECT_NEAR(normalised[i], plain[i] / n, 1e-12 * std::abs(plain[i] / n)) << i;
  EXPECT_NE(plain[1], 0);
}

TEST(StepNormalisation, DoesNotDependOnTheSizeOfG) {
  const Vec3<double> e(0.1, 0.3, -0.1);
  const Mat32<double> G = kinematic_sensitivity(0.01);
  const Vec3<double> exact = one_step(StepNormalisation::cost, e, G);
  const Vec3<double> small = one_step(StepNormalisation::cost, e, Mat32<double>(0.15 * G));
  for (int i = 1; i < 3; ++i) EXPECT_NEAR(small[i], exact[i], 1e-12 * std::abs(exact[i]));
  // Without it a G of 0.15× moves the gains 0.15× as far.
  const Vec3<double> plain = one_step(StepNormalisation::none, e, G);
  const Vec3<double> plain_small = one_step(StepNormalisation::none, e, Mat32<double>(0.15 * G));
  EXPECT_NEAR(plain_small[1], 0.15 * plain[1], 1e-12 * std::abs(plain[1]));
}

TEST(StepNormalisation, LargeErrorsOfEverySizeMoveTheGainsAlike) {
  // ∂J/∂K_y is quadratic in the error (the paper's form: the full one adds
  // a cubic term); normalised, a 10× larger error (far above ε) moves K_y
  // by about the same, where the plain step moves it 100× as far.
  const Mat32<double> G = kinematic_sensitivity(0.01);
  const Vec3<double> e(0.3, 0.9, 0.6);
  const GradientForm paper = GradientForm::paper;
  const Vec3<double> big = one_step(StepNormalisation::cost, 10 * e, G, paper);
  const Vec3<double> small = one_step(StepNormalisation::cost, e, G, paper);
  const double ratio_expected = (0.25 + e.squaredNorm()) / (0.25 + 100 * e.squaredNorm()) * 100;
  EXPECT_NEAR(big[1] / small[1], ratio_expected, 1e-9 * ratio_expected);
  EXPECT_GT(big[1] / small[1], 0.9);
  EXPECT_LT(big[1] / small[1], 1.25);
  const Vec3<double> plain_big = one_step(StepNormalisation::none, 10 * e, G, paper);
  const Vec3<double> plain_small = one_step(StepNormalisation::none, e, G, paper);
  EXPECT_NEAR(plain_big[1] / plain_small[1], 100, 1e-9);
}

TEST(StepNormalisation, ScaleIsValidated) {
  GainTunerParams<double> p;
  p.normalisation_scale = 0;
  const ParamError e = p.validate();
  EXPECT_FALSE(e.ok());
  EXPECT_STREQ(e.key, "controller.adaptive.normalisation_scale");
}

}  // namespace
}  // namespace backstep
