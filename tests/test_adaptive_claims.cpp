// The comparison's claims (docs/results/comparison.md, "Where the paper's claims hold and where
// they do not"), measured on the paper's scenarios. The bounds are the
// claims as the README words them; the table figures themselves are held
// to their printed digits by test_readme_figures.
#include "test_support.hpp"

#include <array>
#include <map>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

struct RunResult {
  double iae;
  Vec3<double> gain_change_last_20;  // max − min of each gain over the last 20 %
  Vec3<double> final_gains;
  double max_position_error;  // after the first row
  bool gains_in_bounds;
};

RunResult run(const ScenarioConfig& s, const std::string& controller) {
  ScenarioRun<double> r(s, controller);
  EXPECT_EQ(r.simulation().run(), 0);
  const auto& log = r.simulation().log();
  RunResult out{r.simulation().metrics().position_iae, Vec3<double>::Zero(), Vec3<double>::Zero(), 0, true};
  const std::size_t tail = log.size() * 8 / 10;
  Vec3<double> lo = Vec3<double>::Constant(1e300), hi = -lo;
  const auto& a = s.controller.adaptive;
  for (std::size_t i = 0; i < log.size(); ++i) {
    const Vec3<double> k(log[i].k_x, log[i].k_y, log[i].k_theta);
    if (i >= tail) {
      lo = lo.cwiseMin(k);
      hi = hi.cwiseMax(k);
    }
    if (controller != "fixed")
      out.gains_in_bounds = out.gains_in_bounds && (k.array() >= a.k_min.array()).all() &&
                            (k.array() <= a.k_max.array()).all();
    if (i > 0) out.max_position_error = std::max(out.max_position_error, std::hypot(log[i].e_x, log[i].e_y));
  }
  out.gain_change_last_20 = hi - lo;
  out.final_gains << log.back().k_x, log.back().k_y, log.back().k_theta;
  return out;
}

ScenarioConfig detuned(ScenarioConfig s) {
  s.controller.backstepping.gains = {1, 5, 2};
  return s;
}

// README: "From well-tuned gains adaptation changes little (within ±1.5 %)".
TEST(AdaptiveClaims, WithinOnePointFivePercentOfFixedFromThePaperGains) {
  for (const std::string& name : paper_scenario_names()) {
    const ScenarioConfig s = paper_scenario(name);
    const double fixed = run(s, "fixed").iae;
    for (const char* c : {"adaptive-exact", "adaptive-nn"}) {
      const double iae = run(s, c).iae;
      EXPECT_LE(std::abs(iae / fixed - 1), 0.015) << name << " " << c << ": " << iae << " vs fixed " << fixed;
    }
  }
}

// README: "From badly tuned gains both adaptive controllers cut the
// position IAE by 26–57 % (mean 43.5 % exact, 41.4 % network)", and "over the
// last 20 % of each detuned run K_y and K_θ move by at most 0.08 and 0.05
// (rectangular, at its last corner), elsewhere by less than 2e-4".
TEST(AdaptiveClaims, CutTheErrorFromDetunedGainsAndTheGainsSettle) {
  for (const char* c : {"adaptive-exact", "adaptive-nn"}) {
    double mean_cut = 0;
    for (const std::string& name : paper_scenario_names()) {
      const ScenarioConfig s = detuned(paper_scenario(name));
      const double fixed = run(s, "fixed").iae;
      const RunResult a = run(s, c);
      const double cut = 1 - a.iae / fixed;
      mean_cut += cut / 4;
      std::printf("detuned      %-12s %-15s cut %.1f %%, final K_y %.1f K_th %.1f, "
                  "change over the last 20 %%: %.3g, %.3g\n",
                  name.c_str(), c, 100 * cut, a.final_gains[1], a.final_gains[2], a.gain_change_last_20[1],
                  a.gain_change_last_20[2]);
      EXPECT_GE(cut, 0.255) << name << " " << c;  // 26 % as printed
      EXPECT_LE(cut, 0.575) << name << " " << c;
      if (name == "rectangular") {
        EXPECT_LE(a.gain_change_last_20[1], 0.085) << c;  // "at most 0.08", one digit printed
        EXPECT_LE(a.gain_change_last_20[2], 0.055) << c;
      } else {
        EXPECT_LT(a.gain_change_last_20[1], 2e-4) << name << " " << c;
        EXPECT_LT(a.gain_change_last_20[2], 2e-4) << name << " " << c;
      }
    }
    EXPECT_NEAR(100 * mean_cut, std::string(c) == "adaptive-exact" ? 43.5 : 41.4, 0.05) << c;
  }
}

// README: "The paper's simplified gradient (eq. 27) is harmful … from
// detuned gains it makes tracking worse than no adaptation at all: IAE
// 7.05 m s on the linear scenario (fixed 1.49, full gradient 0.88), 6.79 on
// the circle (fixed 2.17, full 1.60)".
TEST(AdaptiveClaims, PaperGradientIsWorseThanNoAdaptationFromDetunedGains) {
  const std::map<std::string, std::array<double, 3>> readme = {{"linear", {7.05, 1.49, 0.88}},
                                                               {"circular", {6.79, 2.17, 1.60}}};
  for (const auto& [name, figures] : readme) {
    ScenarioConfig s = detuned(paper_scenario(name));
    const double fixed = run(s, "fixed").iae, full = run(s, "adaptive-exact").iae;
    s.controller.adaptive.gradient = GradientForm::paper;
    const RunResult paper = run(s, "adaptive-exact");
    std::printf("detuned %-9s paper gradient IAE %.3f, fixed %.3f, full gradient %.3f; final K_y %.1f K_th %.1f\n",
                name.c_str(), paper.iae, fixed, full, paper.final_gains[1], paper.final_gains[2]);
    EXPECT_GT(paper.iae, fixed) << name;  // harmful: worse than not adapting
    EXPECT_LT(full, fixed) << name;       // the full gradient is what helps
    EXPECT_NEAR(paper.iae, figures[0], 0.005) << name;
    EXPECT_NEAR(fixed, figures[1], 0.005) << name;
    EXPECT_NEAR(full, figures[2], 0.005) << name;
  }
}

// "The network helps under model mismatch", examined: adaptive-nn against
// adaptive-exact on circular_mismatch for several networks (weight and
// excitation seeds), and against adaptive-exact with its learning rates
// scaled to adaptive-nn's effective step. The effective step is measured:
// along the adaptive-nn run, the least-squares factor r with
// η_nn ⊙ g_nn ≈ r η_exact ⊙ g_exact, where g_exact is the gradient the exact
// Jacobian gives for the same error and command.
struct NnVsExact {
  double nn_iae, effective_step;
};

NnVsExact run_nn_measuring_effective_step(const ScenarioConfig& s) {
  ScenarioRun<double> r(s, "adaptive-nn");
  auto& c = dynamic_cast<AdaptiveNnController<double>&>(r.controller());
  const double T = s.control_period;
  const Vec3<double> eta_nn = s.controller.nn_learning_rate, eta_ex = s.controller.adaptive.learning_rate;
  double num = 0, den = 0;
  while (!r.simulation().done()) {
    r.simulation().step();
    const auto& log = r.simulation().log();
    const std::size_t k = log.size() - 1;
    if (k == 0) continue;
    const auto &now = log[k], &prev = log[k - 1];
    if (has(static_cast<Status>(unsigned(prev.status)), Status::command_limited)) continue;  // a zeroed row
    const Vec3<double> e(now.e_x, now.e_y, now.e_theta), e_prev(prev.e_x, prev.e_y, prev.e_theta);
    const Mat32<double> G = rotate_sensitivity(arc_sensitivity(Vec2<double>(prev.v_c, prev.omega_c), T),
                                               wrap_angle(now.theta - prev.theta));
    const Vec3<double> g_ex = cost_gradient(e, G, command_gain_sensitivity(e_prev, prev.v_r),
                                            s.controller.adaptive.cost_weights, s.controller.adaptive.gradient);
    const Vec3<double> step_ex = eta_ex.cwiseProduct(g_ex), step_nn = eta_nn.cwiseProduct(c.tuner().last_gradient());
    num += step_nn.dot(step_ex);
    den += step_ex.squaredNorm();
  }
  EXPECT_EQ(r.simulation().faults(), 0);
  return {r.simulation().metrics().position_iae, num / den};
}

// What survives (README "Under model mismatch"): at the default rates
// adaptive-nn beats adaptive-exact for every network tried; but its
// effective step is 0.2–0.3× adaptive-exact's, and adaptive-exact's IAE on
// circular_mismatch falls steadily as its rates are lowered, so at the same
// effective step the exact Jacobian is as good (within 0.1 %) or better.
TEST(AdaptiveClaims, NetworkAgainstExactJacobianUnderModelMismatch) {
  for (bool det : {false, true}) {
    ScenarioConfig s = paper_scenario("circular_mismatch");
    if (det) s = detuned(s);
    const char* label = det ? "detuned" : "paper gains";
    const double fixed = run(s, "fixed").iae, exact = run(s, "adaptive-exact").iae;
    for (int seed = 0; seed < 5; ++seed) {
      ScenarioConfig n = s;
      n.controller.direct_model.seed = std::uint64_t(1 + seed);
      n.controller.excitation.seed = std::uint64_t(7 + seed);
      const NnVsExact nn = run_nn_measuring_effective_step(n);
      ScenarioConfig scaled = s;
      scaled.controller.adaptive.learning_rate *= nn.effective_step;
      const double exact_scaled = run(scaled, "adaptive-exact").iae;
      std::printf("circular_mismatch %-11s seeds %d/%d: fixed %.4f, adaptive-exact %.4f, adaptive-nn %.4f "
                  "(effective step %.2fx), adaptive-exact at that step %.4f\n",
                  label, 1 + seed, 7 + seed, fixed, exact, nn.nn_iae, nn.effective_step, exact_scaled);
      EXPECT_LT(nn.nn_iae, exact) << label << " seed " << seed;
      EXPECT_GT(nn.effective_step, 0.15) << label << " seed " << seed;
      EXPECT_LT(nn.effective_step, 0.35) << label << " seed " << seed;
      EXPECT_LT(exact_scaled, 1.001 * nn.nn_iae) << label << " seed " << seed;
    }
    double previous = 1e300;
    for (double f : {1.0, 0.7, 0.5, 0.3, 0.2, 0.1}) {
      ScenarioConfig scaled = s;
      scaled.controller.adaptive.learning_rate *= f;
      const double iae = run(scaled, "adaptive-exact").iae;
      std::printf("circular_mismatch %-11s adaptive-exact at %.1fx its rates: IAE %.4f\n", label, f, iae);
      EXPECT_LT(iae, previous) << label << " x" << f;
      previous = iae;
    }
  }
}

// A grid of learning rates spanning 100× around the defaults. README:
// "Learning rates from 0.1× to 10× the defaults keep every run in bounds:
// the gains within [K_min, K_max] and the position error never above the
// largest of the fixed-gain run from the same start (+1 mm)". (The largest
// error is the initial offset's transient, before the gains have moved;
// the sinusoid starts on the reference with a 45° heading error.)
TEST(AdaptiveClaims, NoLearningRateInTheGridDiverges) {
  for (const std::string& name : paper_scenario_names()) {
    const double fixed_max = run(detuned(paper_scenario(name)), "fixed").max_position_error;
    for (double factor : {0.1, 0.3, 1.0, 3.0, 10.0}) {
      for (const char* c : {"adaptive-exact", "adaptive-nn"}) {
        ScenarioConfig s = detuned(paper_scenario(name));
        s.controller.adaptive.learning_rate *= factor;
        s.controller.nn_learning_rate *= factor;
        const RunResult r = run(s, c);
        EXPECT_TRUE(r.gains_in_bounds) << name << " " << c << " ×" << factor;
        EXPECT_LE(r.max_position_error, fixed_max + 1e-3) << name << " " << c << " ×" << factor;
        EXPECT_TRUE(std::isfinite(r.iae));
      }
    }
  }
}

}  // namespace
}  // namespace backstep
