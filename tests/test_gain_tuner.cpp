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

// The worst relative error, over 500 random one-step problems with v_r drawn
// from [vr_lo, vr_hi], of the library's gradient against central
// differences of J: with G by differences of the arc step and with the
// analytic arc G (adaptive-exact's).
struct GradientErrors {
  double exact_G = 0, kinematic_G = 0;
};

GradientErrors gradient_errors_against_finite_differences(unsigned seed, double vr_lo, double vr_hi) {
  test::Rng rng(seed);
  GradientErrors worst;
  for (int i = 0; i < 500; ++i) {
    OneStep m;
    m.q << rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3);
    m.q_r_next = m.q + Vec3<double>(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-1, 1));
    m.v_r = rng.uniform(vr_lo, vr_hi);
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
    worst.exact_G = std::max(worst.exact_G, (g_exact - fd).norm() / scale);
    // The library's G for adaptive-exact: the analytic arc Jacobian, rotated
    // into the frame of the heading after the step.
    const double dtheta = wrap_angle(q1[2] - m.q[2]);
    const Vec3<double> g_kin =
        cost_gradient(e1, rotate_sensitivity(arc_sensitivity(vc, m.T), dtheta), dvc, m.gamma, GradientForm::full);
    worst.kinematic_G = std::max(worst.kinematic_G, (g_kin - fd).norm() / scale);
  }
  return worst;
}

TEST(GainGradient, MatchesFiniteDifferencesOfTheCostThroughTheOneStepModel) {
  const GradientErrors worst = gradient_errors_against_finite_differences(30, 0.1, 1.0);
  std::printf("gain gradient vs finite differences: G by differences %.2e, analytic arc G %.2e (relative)\n",
              worst.exact_G, worst.kinematic_G);
  EXPECT_LT(worst.exact_G, 1e-4);
  EXPECT_LT(worst.kinematic_G, 1e-4);
}

// Reversing (v_r < 0): the law's heading term is |v_r| K_θ sin e_θ (the
// reverse form), so ∂ω_c/∂K_θ = |v_r| sin e_θ, not v_r sin e_θ; the
// gradient matches finite differences of the cost for both signs.
TEST(GainGradient, MatchesFiniteDifferencesWhenReversing) {
  const GradientErrors worst = gradient_errors_against_finite_differences(33, -1.0, -0.1);
  EXPECT_LT(worst.exact_G, 1e-4);
  EXPECT_LT(worst.kinematic_G, 1e-4);
  const Vec3<double> e(0.1, -0.2, 0.4);
  EXPECT_EQ(command_gain_sensitivity(e, -0.7)(1, 2), command_gain_sensitivity(e, 0.7)(1, 2));
  EXPECT_EQ(command_gain_sensitivity(e, -0.7)(1, 1), -command_gain_sensitivity(e, 0.7)(1, 1));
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

// GainTuner::step against the formula of gain_tuner.hpp, written out
// element by element here (not through cost_gradient):
//   g = ∂J/∂α = Σ_i γ_i e_i Σ_c (−G + d e₃ᵀ G)_{ic} (∂v_c/∂α)_{cj},  d = [e_y, −e_x, 0]
//   α ← clip(α − m ⊙ (s η ⊙ g / (1 + ‖g‖/g₀) + σ dt (α − α₀)), K_min, K_max)
//   s = max(0, 1 − 1/ρ), ρ = ‖(e_pos/δ_pos, e_θ/δ_θ)‖ (the dead zone; a δ of 0 does not count)
// Every term is on in some trials and off in others; the damping floor is
// off here (its own test below).
struct TunerCase {
  GainTunerParams<double> p;
  Vec3<double> alpha0, alpha, e;
  Mat32<double> G;
  Mat23<double> dvc;
  double dt;
};

Vec3<double> formula_gradient(const TunerCase& c) {
  const Vec3<double> d(c.e[1], -c.e[0], 0);
  Vec3<double> g = Vec3<double>::Zero();
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      for (int col = 0; col < 2; ++col) {
        const double de = -c.G(i, col) + (c.p.gradient == GradientForm::full ? d[i] * c.G(2, col) : 0.0);
        g[j] += c.p.cost_weights[i] * c.e[i] * de * c.dvc(col, j);
      }
  return g;
}

double dead_zone_scale(const TunerCase& c) {
  const Vec2<double> dz = c.p.dead_zone;
  if (dz[0] == 0 && dz[1] == 0) return 1;
  const double rho = std::hypot(dz[0] > 0 ? std::hypot(c.e[0], c.e[1]) / dz[0] : 0.0, dz[1] > 0 ? c.e[2] / dz[1] : 0.0);
  return std::max(0.0, 1 - 1 / rho);
}

Vec3<double> formula_step(const TunerCase& c) {
  Vec3<double> g = formula_gradient(c);
  if (c.p.gradient_scale > 0) g /= 1 + g.norm() / c.p.gradient_scale;
  g *= dead_zone_scale(c);
  Vec3<double> next = c.alpha;
  for (int i = 0; i < 3; ++i) {
    if (!c.p.adapt[i]) continue;
    next[i] -= c.p.learning_rate[i] * g[i] + c.p.leakage * c.dt * (c.alpha[i] - c.alpha0[i]);
    next[i] = std::min(std::max(next[i], c.p.k_min[i]), c.p.k_max[i]);
  }
  return next;
}

TEST(TunerLaw, OneStepIsTheDocumentedFormula) {
  test::Rng rng(41);
  int clipped = 0, normalised = 0, leaking = 0, masked = 0, zoned = 0, inside_zone = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    TunerCase c;
    c.p.min_damping = 0;
    for (int i = 0; i < 3; ++i) {
      c.p.cost_weights[i] = rng.uniform(0, 50);
      c.p.learning_rate[i] = rng.uniform(0, 300);
      c.p.adapt[i] = rng.uniform(0, 1) < 0.7;
      c.p.k_min[i] = rng.uniform(0.1, 2);
      c.p.k_max[i] = c.p.k_min[i] + rng.uniform(1, 100);
      c.alpha0[i] = rng.uniform(c.p.k_min[i], c.p.k_max[i]);
      c.e[i] = rng.uniform(-1, 1);
    }
    c.p.gradient = trial % 2 ? GradientForm::full : GradientForm::paper;
    c.p.gradient_scale = trial % 3 ? rng.uniform(0.01, 2) : 0.0;
    c.p.leakage = trial % 5 ? rng.uniform(0.1, 20) : 0.0;
    // Dead zone: off, on in one component or both; sized so that some errors fall inside it.
    const int zone = trial % 7;
    c.p.dead_zone << (zone == 1 || zone == 3 ? rng.uniform(0.05, 1.5) : 0.0),
        (zone == 2 || zone == 3 ? rng.uniform(0.05, 1.0) : 0.0);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 2; ++j) c.G(i, j) = rng.uniform(-0.02, 0.02), c.dvc(j, i) = rng.uniform(-2, 2);
    c.dt = rng.uniform(0.001, 0.05);
    GainTuner<double> t(c.p, KanayamaGains<double>::from_vector(c.alpha0));
    // Move away from α₀ first (leakage acts on α − α₀), with some other error.
    Vec3<double> e0(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    ASSERT_FALSE(is_fault(t.step(e0, c.G, c.dvc, c.dt)));
    c.alpha = t.gain_vector();
    const Vec3<double> expected = formula_step(c);
    const Status s = t.step(c.e, c.G, c.dvc, c.dt);
    ASSERT_FALSE(is_fault(s));
    for (int i = 0; i < 3; ++i)
      ASSERT_NEAR(t.gain_vector()[i], expected[i], 1e-12 * (1 + std::abs(expected[i]))) << "trial " << trial << " gain " << i;
    EXPECT_TRUE(t.last_gradient().isApprox(formula_gradient(c), 1e-12) || formula_gradient(c).norm() < 1e-300);
    // The status says whether the projection acted.
    Vec3<double> unclipped = c.alpha;
    {
      TunerCase wide = c;
      wide.p.k_min.setConstant(-1e300);
      wide.p.k_max.setConstant(1e300);
      unclipped = formula_step(wide);
    }
    const bool any_clip = unclipped != expected;
    EXPECT_EQ(has(s, Status::gains_clipped), any_clip) << trial;
    clipped += any_clip;
    normalised += c.p.gradient_scale > 0;
    leaking += c.p.leakage > 0 && c.alpha != c.alpha0;
    masked += !c.p.adapt.all();
    const double zone_scale = dead_zone_scale(c);
    inside_zone += zone_scale == 0;
    zoned += zone_scale > 0 && zone_scale < 1;
  }
  // Each branch was taken often enough to matter.
  EXPECT_GT(clipped, 100);
  EXPECT_GT(normalised, 1000);
  EXPECT_GT(leaking, 1000);
  EXPECT_GT(masked, 1000);
  EXPECT_GT(zoned, 300);       // the dead zone scaled the step
  EXPECT_GT(inside_zone, 50);  // the error inside the zone: only leakage moved the gains
}

// With zero error there is no gradient, and leakage σ pulls the adapted
// gains back to α₀: α − α₀ shrinks by (1 − σ dt) each step, e^{−σ t} over
// time t; frozen gains stay where they are.
TEST(TunerLaw, LeakageReturnsTheGainsToTheInitialOnesAtRateSigma) {
  GainTunerParams<double> p;
  p.leakage = 0.5;                         // [1/s]
  p.learning_rate << 0, 2000, 200;
  p.min_damping = 0;
  const KanayamaGains<double> initial{1, 55, 15};
  GainTuner<double> t(p, initial);
  const Mat32<double> G = kinematic_sensitivity(0.01);
  const Vec3<double> e(0.3, -0.4, 0.2);
  for (int k = 0; k < 50; ++k) t.step(e, G, command_gain_sensitivity(e, 0.5), 0.01);
  const Vec3<double> moved = t.gain_vector() - initial.vector();
  ASSERT_GT(std::abs(moved[1]), 1.0);
  ASSERT_GT(std::abs(moved[2]), 0.1);
  const double dt = 0.01;
  const Vec3<double> zero = Vec3<double>::Zero();
  Vec3<double> before = moved;
  for (int k = 0; k < 200; ++k) {  // 2 s = 1/σ
    ASSERT_EQ(t.step(zero, G, command_gain_sensitivity(zero, 0.5), dt), Status::ok);
    const Vec3<double> now = t.gain_vector() - initial.vector();
    EXPECT_NEAR(now[1], (1 - p.leakage * dt) * before[1], 1e-12 * std::abs(before[1]));
    EXPECT_NEAR(now[2], (1 - p.leakage * dt) * before[2], 1e-12 * std::abs(before[2]));
    EXPECT_EQ(now[0], 0.0);  // K_x frozen
    before = now;
  }
  const Vec3<double> after = t.gain_vector() - initial.vector();
  EXPECT_NEAR(after[1] / moved[1], std::exp(-1.0), 2e-3);  // (1 − σ dt)^200 = e^{−1} (1 − 1.25e-3)
  EXPECT_NEAR(after[2] / moved[2], std::exp(-1.0), 2e-3);
  // Without leakage the gains stay put when the error is zero.
  p.leakage = 0;
  GainTuner<double> still(p, initial);
  for (int k = 0; k < 50; ++k) still.step(e, G, command_gain_sensitivity(e, 0.5), 0.01);
  const Vec3<double> held = still.gain_vector();
  for (int k = 0; k < 100; ++k) still.step(zero, G, command_gain_sensitivity(zero, 0.5), dt);
  EXPECT_EQ(still.gain_vector(), held);
}

// g₀ bounds the step: |Δα_i| ≤ η_i g₀ however large the gradient; the step
// is η g / (1 + ‖g‖/g₀) for small and large gradients alike.
TEST(TunerLaw, GradientScaleBoundsTheStep) {
  GainTunerParams<double> p;
  p.gradient_scale = 0.01;
  p.min_damping = 0;
  p.k_min.setConstant(1e-3);
  p.k_max.setConstant(1e6);
  const KanayamaGains<double> initial{1, 55, 15};
  const Mat32<double> G = kinematic_sensitivity(0.01);
  for (const double size : {1e-2, 1.0, 10.0, 1e3}) {
    const Vec3<double> e = size * Vec3<double>(0.3, -0.4, 0.2);
    const Mat23<double> dvc = command_gain_sensitivity(e, 0.5);
    GainTuner<double> scaled(p, initial);
    scaled.step(e, G, dvc, 0.01);
    const Vec3<double> g = scaled.last_gradient();  // reported before normalisation
    EXPECT_EQ(g, cost_gradient(e, G, dvc, p.cost_weights, p.gradient));
    const Vec3<double> ds = scaled.gain_vector() - initial.vector();
    for (int i = 1; i < 3; ++i) {
      const double raw = -p.learning_rate[i] * g[i];
      EXPECT_NEAR(ds[i], raw / (1 + g.norm() / p.gradient_scale), 1e-12) << size;
      EXPECT_LE(std::abs(ds[i]), p.learning_rate[i] * p.gradient_scale * (1 + 1e-12)) << size;
    }
  }
}

// The damping floor K_θ ≥ 2 ζ_min √K_y: K_θ is raised to it; when K_θ is
// frozen or at K_max, K_y is lowered to (K_θ / 2ζ_min)² instead.
TEST(TunerLaw, DampingFloorRaisesKthetaOrCapsKy) {
  GainTunerParams<double> p;
  p.min_damping = 1.5;
  p.learning_rate << 0, 1e5, 0;  // moves K_y only
  const KanayamaGains<double> initial{1, 20, 15};  // ζ = 15 / (2√20) = 1.68
  const Mat32<double> G = kinematic_sensitivity(0.01);
  // ∂J/∂K_y = T v_r e_y (γx e_x e_y − γy e_x e_y − γθ e_θ) = −0.0115 here: K_y rises to K_max = 400.
  const Vec3<double> push(0.2, 0.5, -0.3);
  const Mat23<double> dvc = command_gain_sensitivity(push, 0.5);
  GainTuner<double> probe(p, initial);
  EXPECT_EQ(probe.step(push, G, dvc, 0.01), Status::gains_clipped);
  ASSERT_EQ(probe.gain_vector()[1], 400.0);
  const double ky = probe.gain_vector()[1];
  EXPECT_NEAR(probe.gain_vector()[2], 2 * 1.5 * std::sqrt(ky), 1e-12);  // raised to the floor
  // K_θ frozen: K_y is capped instead.
  p.adapt << false, true, false;
  GainTuner<double> frozen(p, initial);
  EXPECT_EQ(frozen.step(push, G, dvc, 0.01), Status::gains_clipped);
  EXPECT_EQ(frozen.gain_vector()[2], 15.0);
  EXPECT_NEAR(frozen.gain_vector()[1], std::pow(15.0 / (2 * 1.5), 2), 1e-12);
  // K_θ at its K_max: raised to K_max, K_y capped to match.
  p.adapt << false, true, true;
  p.k_max[2] = 16;
  GainTuner<double> capped(p, initial);
  EXPECT_EQ(capped.step(push, G, dvc, 0.01), Status::gains_clipped);
  EXPECT_EQ(capped.gain_vector()[2], 16.0);
  EXPECT_NEAR(capped.gain_vector()[1], std::pow(16.0 / 3.0, 2), 1e-12);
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
