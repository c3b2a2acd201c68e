// The comparison's claims (issue "adaptive gain tuning"), measured on the
// paper's scenarios. The bounds are the claims themselves, not tuned to
// the measurements; the measured values are printed for the README.
#include "test_support.hpp"

#include <map>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

struct RunResult {
  double iae;
  Vec3<double> gain_change_last_20;  // max − min of each gain over the last 20 %
  Vec3<double> final_gains;
  double max_position_error;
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
    out.max_position_error = std::max(out.max_position_error, std::hypot(log[i].e_x, log[i].e_y));
  }
  out.gain_change_last_20 = hi - lo;
  out.final_gains << log.back().k_x, log.back().k_y, log.back().k_theta;
  return out;
}

ScenarioConfig detuned(ScenarioConfig s) {
  s.controller.backstepping.gains = {1, 5, 2};
  return s;
}

TEST(AdaptiveClaims, NoWorseThanFixedFromThePaperGains) {
  for (const std::string& name : paper_scenario_names()) {
    const ScenarioConfig s = paper_scenario(name);
    const double fixed = run(s, "fixed").iae;
    for (const char* c : {"adaptive-exact", "adaptive-nn"}) {
      const double iae = run(s, c).iae;
      std::printf("paper gains  %-12s %-15s IAE %.4f vs fixed %.4f (%+.1f %%)\n", name.c_str(), c, iae, fixed,
                  100 * (iae / fixed - 1));
      EXPECT_LE(iae, 1.05 * fixed) << name << " " << c;
    }
  }
}

TEST(AdaptiveClaims, CutTheErrorFromDetunedGains) {
  for (const char* c : {"adaptive-exact", "adaptive-nn"}) {
    double mean_cut = 0;
    for (const std::string& name : paper_scenario_names()) {
      const ScenarioConfig s = detuned(paper_scenario(name));
      const double fixed = run(s, "fixed").iae;
      const RunResult a = run(s, c);
      const double cut = 1 - a.iae / fixed;
      mean_cut += cut / 4;
      std::printf("detuned      %-12s %-15s IAE %.4f vs fixed %.4f: cut %.1f %%, final K_y %.1f K_th %.1f, "
                  "change over the last 20 %%: %.3g, %.3g\n",
                  name.c_str(), c, a.iae, fixed, 100 * cut, a.final_gains[1], a.final_gains[2],
                  a.gain_change_last_20[1], a.gain_change_last_20[2]);
      EXPECT_GE(cut, 0.20) << name << " " << c;
      // The gains settle: over the last 20 % they move by less than 10 % of their value.
      EXPECT_LT(a.gain_change_last_20[1], 0.10 * a.final_gains[1]) << name << " " << c;
      EXPECT_LT(a.gain_change_last_20[2], 0.10 * a.final_gains[2]) << name << " " << c;
    }
    std::printf("detuned      mean cut %-15s %.1f %%\n", c, 100 * mean_cut);
    EXPECT_GE(mean_cut, 0.30) << c;
  }
}

TEST(AdaptiveClaims, NetworkBeatsExactJacobianUnderModelMismatch) {
  for (bool det : {false, true}) {
    ScenarioConfig s = paper_scenario("circular_mismatch");
    if (det) s = detuned(s);
    const double exact = run(s, "adaptive-exact").iae, nn = run(s, "adaptive-nn").iae;
    const double fixed = run(s, "fixed").iae;
    std::printf("circular_mismatch %s: fixed %.4f, adaptive-exact %.4f, adaptive-nn %.4f\n",
                det ? "detuned" : "paper gains", fixed, exact, nn);
    EXPECT_LT(nn, exact);
  }
}

// A grid of learning rates spanning 100× around the defaults: no run
// diverges (gains in bounds, error bounded by the initial offset).
TEST(AdaptiveClaims, NoLearningRateInTheGridDiverges) {
  for (double factor : {0.1, 0.3, 1.0, 3.0, 10.0}) {
    for (const std::string& name : paper_scenario_names()) {
      for (const char* c : {"adaptive-exact", "adaptive-nn"}) {
        ScenarioConfig s = detuned(paper_scenario(name));
        s.controller.adaptive.learning_rate *= factor;
        s.controller.nn_learning_rate *= factor;
        const RunResult r = run(s, c);
        EXPECT_TRUE(r.gains_in_bounds) << name << " " << c << " ×" << factor;
        EXPECT_LT(r.max_position_error, 1.6) << name << " " << c << " ×" << factor;  // initial offsets ≤ 1.5 m
        EXPECT_TRUE(std::isfinite(r.iae));
      }
    }
  }
}

}  // namespace
}  // namespace backstep
