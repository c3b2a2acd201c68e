#include "test_support.hpp"

#include "backstep/adaptive_controller.hpp"
#include "backstep/scenario.hpp"

namespace backstep {
namespace {

// The one-step model the gradient is a derivative of: the robot moves at
// the command of Kanayama's law for one period T (perfect velocity
// tracking), the reference moves on; J = ½ eᵀΓe of the error afterwards.
struct OneStep {
  Vec3<double> q, q_r_next;
  double v_r, omega_r, T;
  Vec3<double> gamma;

  Vec3<double> error_before() const { return tracking_error(q_r_prev(), q); }
  Vec3<double> q_r_prev() const { return integrate_arc(q_r_next, Vec2<double>(v_r, omega_r), -T); }
  Vec3<double> pose_after(const Vec3<double>& k) const {
    const Vec2<double> vc = kanayama_law(error_before(), v_r, omega_r, KanayamaGains<double>::from_vector(k));
    return integrate_arc(q, vc, T);
  }
  double cost(const Vec3<double>& k) const {
    const Vec3<double> e = tracking_error(q_r_next, pose_after(k));
    return 0.5 * e.dot(gamma.cwiseProduct(e));
  }
};

TEST(GainGradient, MatchesFiniteDifferencesOfTheCostThroughTheOneStepModel) {
  test::Rng rng(30);
  double worst_exact_G = 0, worst_kinematic_G = 0;
  for (int i = 0; i < 500; ++i) {
    OneStep m;
    m.q << rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3);
    m.q_r_next = m.q + Vec3<double>(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-1, 1));
    m.v_r = rng.uniform(0.1, 1.0);
    m.omega_r = rng.uniform(-1, 1);
    m.T = 0.01;
    m.gamma << 1, 50, 1;
    const Vec3<double> k(rng.uniform(0.5, 3), rng.uniform(5, 100), rng.uniform(2, 30));
    // Central differences of J in each gain.
    Vec3<double> fd;
    for (int j = 0; j < 3; ++j) {
      const double h = 1e-6 * (1 + k[j]);
      Vec3<double> kp = k, km = k;
      kp[j] += h;
      km[j] -= h;
      fd[j] = (m.cost(kp) - m.cost(km)) / (2 * h);
    }
    const Vec3<double> q1 = m.pose_after(k);
    const Vec3<double> e1 = tracking_error(m.q_r_next, q1);
    const Mat23<double> dvc = command_gain_sensitivity(m.error_before(), m.v_r);
    // G exactly: finite differences of the arc step in v_c, in the frame of q1.
    const Vec2<double> vc = kanayama_law(m.error_before(), m.v_r, m.omega_r, KanayamaGains<double>::from_vector(k));
    Mat32<double> G;
    for (int j = 0; j < 2; ++j) {
      Vec2<double> a = vc, b = vc;
      a[j] += 1e-7;
      b[j] -= 1e-7;
      Vec3<double> d = integrate_arc(m.q, a, m.T) - integrate_arc(m.q, b, m.T);
      G.col(j) = world_to_robot(q1[2]) * d / 2e-7;
    }
    const Vec3<double> g_exact = cost_gradient(e1, G, dvc, m.gamma, GradientForm::full);
    const double scale = 1e-12 + fd.norm();
    worst_exact_G = std::max(worst_exact_G, (g_exact - fd).norm() / scale);
    // The library's G for adaptive-exact: the analytic arc Jacobian, rotated
    // into the frame of the heading after the step.
    const double dtheta = wrap_angle(q1[2] - m.q[2]);
    const Vec3<double> g_kin =
        cost_gradient(e1, rotate_sensitivity(arc_sensitivity(vc, m.T), dtheta), dvc, m.gamma, GradientForm::full);
    worst_kinematic_G = std::max(worst_kinematic_G, (g_kin - fd).norm() / scale);
  }
  std::printf("gain gradient vs finite differences: G by differences %.2e, analytic arc G %.2e (relative)\n",
              worst_exact_G, worst_kinematic_G);
  EXPECT_LT(worst_exact_G, 1e-4);
  EXPECT_LT(worst_kinematic_G, 1e-4);
}

TEST(GainGradient, ArcSensitivityIsTheJacobianOfTheArcStep) {
  test::Rng rng(32);
  for (int i = 0; i < 1000; ++i) {
    const Vec3<double> q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3));
    Vec2<double> nu(rng.uniform(-1.5, 1.5), rng.uniform(-30, 30));
    if (i % 4 == 0) nu[1] = rng.uniform(-1e-3, 1e-3);  // the series branch
    const double T = 0.01;
    const Mat32<double> G = arc_sensitivity(nu, T);
    for (int j = 0; j < 2; ++j) {
      Vec2<double> a = nu, b = nu;
      a[j] += 1e-6;
      b[j] -= 1e-6;
      Vec3<double> d = integrate_arc(q, a, T) - integrate_arc(q, b, T);
      d[2] = wrap_angle(d[2]);
      const Vec3<double> fd = world_to_robot(q[2]) * d / 2e-6;
      EXPECT_LT((fd - G.col(j)).norm(), 1e-9) << i << " " << j;
    }
  }
  // To first order in T it is T [[1,0],[0,0],[0,1]] (docs/theory.md 8.1).
  EXPECT_LT((arc_sensitivity(Vec2<double>(0.5, 0.3), 1e-4) - kinematic_sensitivity(1e-4)).norm(), 1e-7);
}

TEST(GainGradient, ExactJacobianReducesToMathMdClosedForm) {
  test::Rng rng(31);
  const Vec3<double> gamma(1, 50, 1);
  const double T = 0.01;
  for (int i = 0; i < 100; ++i) {
    const Vec3<double> e(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3));
    const double vr = rng.uniform(0, 1);
    const Mat23<double> dvc = command_gain_sensitivity(e, vr);
    const Vec3<double> paper = cost_gradient(e, kinematic_sensitivity(T), dvc, gamma, GradientForm::paper);
    EXPECT_NEAR(paper[0], -T * gamma[0] * e[0] * e[0], 1e-12);
    EXPECT_NEAR(paper[1], -T * gamma[2] * vr * e[2] * e[1], 1e-12);
    EXPECT_NEAR(paper[2], -T * gamma[2] * vr * e[2] * std::sin(e[2]), 1e-12);
    const Vec3<double> full = cost_gradient(e, kinematic_sensitivity(T), dvc, gamma, GradientForm::full);
    const double B = gamma[2] * e[2] - (gamma[0] - gamma[1]) * e[0] * e[1];
    EXPECT_NEAR(full[0], -T * gamma[0] * e[0] * e[0], 1e-12);
    EXPECT_NEAR(full[1], -T * vr * e[1] * B, 1e-12);
    EXPECT_NEAR(full[2], -T * vr * std::sin(e[2]) * B, 1e-12);
  }
}

template <class Scalar>
class Tuner : public ::testing::Test {};
TYPED_TEST_SUITE(Tuner, test::Scalars);

TYPED_TEST(Tuner, GainsStayInBoundsForLearningRates100TimesTooLarge) {
  using S = TypeParam;
  for (const std::string& name : paper_scenario_names()) {
    for (bool detuned : {false, true}) {
      ScenarioConfig s = paper_scenario(name);
      if (detuned) s.controller.backstepping.gains = {1, 5, 2};
      s.controller.adaptive.learning_rate *= 100;
      s.controller.adaptive.adapt << true, true, true;  // K_x too: it only grows, so its bound is hit
      ScenarioRun<S> run(s, "adaptive-exact");
      EXPECT_EQ(run.simulation().run(), 0);
      const auto& a = s.controller.adaptive;
      double worst = 0;
      for (const auto& r : run.simulation().log()) {
        EXPECT_GE(r.k_x, S(a.k_min[0]));
        EXPECT_LE(r.k_x, S(a.k_max[0]));
        EXPECT_GE(r.k_y, S(a.k_min[1]));
        EXPECT_LE(r.k_y, S(a.k_max[1]));
        EXPECT_GE(r.k_theta, S(a.k_min[2]));
        EXPECT_LE(r.k_theta, S(a.k_max[2]));
        ASSERT_TRUE(std::isfinite(r.tau_r) && std::isfinite(r.tau_l));
        worst = std::max(worst, std::hypot(double(r.e_x), double(r.e_y)));
      }
      EXPECT_LT(worst, 3.0) << name;  // bounded: never far beyond the initial offset
      const auto& last = run.simulation().log().back();
      EXPECT_LT(std::hypot(double(last.e_x), double(last.e_y)), 0.2) << name;
    }
  }
}

TEST(TunerBehaviour, FrozenGainsDoNotMoveAndDampingIsKept) {
  GainTunerParams<double> p;
  GainTuner<double> t(p, KanayamaGains<double>{1, 55, 15});
  const Mat32<double> G = kinematic_sensitivity(0.01);
  const Vec3<double> e(0.3, -0.4, 0.2);
  const Mat23<double> dvc = command_gain_sensitivity(e, 0.5);
  for (int k = 0; k < 1000; ++k) t.step(e, G, dvc, 0.01);
  EXPECT_EQ(t.gains().k_x, 1.0);  // masked by default
  EXPECT_NE(t.gains().k_y, 55.0);
  EXPECT_GE(t.gains().k_theta, 2 * p.min_damping * std::sqrt(t.gains().k_y) - 1e-9);
  // A fault changes nothing.
  const Vec3<double> before = t.gain_vector();
  EXPECT_EQ(t.step(Vec3<double>(NAN, 0, 0), G, dvc, 0.01), Status::fault_invalid_input);
  EXPECT_EQ(t.step(e, G, dvc, 0), Status::fault_invalid_dt);
  EXPECT_EQ(t.gain_vector(), before);
}

TEST(TunerValidation, NamesTheKey) {
  GainTunerParams<double> p;
  p.k_min[1] = 0;
  EXPECT_EQ(p.validate().message(), "controller.adaptive.k_min.k_y = 0: expected a finite value > 0");
  p = {};
  p.k_max[2] = 0.1;
  EXPECT_STREQ(p.validate().key, "controller.adaptive.k_max.k_theta");
  p = {};
  EXPECT_THROW(GainTuner<double>(p, KanayamaGains<double>{1, 1000, 15}), InvalidParameter);
}

}  // namespace
}  // namespace backstep
