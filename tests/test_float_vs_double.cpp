// Float against double for all five controllers: the firmware ships
// adaptive-nn in float, so float must be the same controller, not merely one
// that also converges. Each paper scenario (and circular_mismatch) runs in
// both; compared per row (position), and at the end (gains, weights).
//
// The tolerances are the claim (docs/results/comparison.md, "Results"): every row's position
// within 1 mm of double's (2 % of the 5 cm reach band), the final gains
// within 0.1 %, the networks' weights within 1 % (Frobenius norm of the
// difference over that of double's; measured worst 0.25 %, nn-computed-torque
// on the line, whose output weights stay small).
#include "test_support.hpp"

#include "backstep/scenario.hpp"

namespace backstep {
namespace float_vs_double_test {
namespace {

constexpr double kPositionTolerance = 1e-3;  // [m] per row
constexpr double kGainTolerance = 1e-3;      // relative, final gains
constexpr double kWeightTolerance = 1e-2;    // relative, ‖W_f − W_d‖ / ‖W_d‖

struct Weights {
  Eigen::MatrixXd V, W;  // empty for a controller without a network
};

template <class S>
Weights weights_of(Controller<S>& c) {
  Weights w;
  if (auto* nn = dynamic_cast<AdaptiveNnController<S>*>(&c)) {
    w.V = nn->source().net().V().template cast<double>();
    w.W = nn->source().net().W().template cast<double>();
  } else if (auto* ct = dynamic_cast<NnComputedTorqueController<S>*>(&c)) {
    w.V = ct->net().V().template cast<double>();
    w.W = ct->net().W().template cast<double>();
  }
  return w;
}

double relative(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const double d = (a - b).norm();
  return d == 0 ? 0.0 : d / b.norm();  // nn-computed-torque starts from W = 0 in both
}

TEST(FloatVsDouble, EveryControllerEveryRow) {
  std::vector<std::string> names = paper_scenario_names();
  names.push_back("circular_mismatch");
  for (const std::string& controller : controller_types()) {
    double worst_pos = 0, worst_gain = 0, worst_weight = 0;
    for (const std::string& name : names) {
      const ScenarioConfig s = paper_scenario(name);
      ScenarioRun<double> d(s, controller);
      ScenarioRun<float> f(s, controller);
      const Weights w0d = weights_of(d.controller()), w0f = weights_of(f.controller());
      EXPECT_EQ(d.simulation().run(), 0) << name << " " << controller;
      EXPECT_EQ(f.simulation().run(), 0) << name << " " << controller;
      const auto& ld = d.simulation().log();
      const auto& lf = f.simulation().log();
      ASSERT_EQ(ld.size(), lf.size());
      double pos = 0;
      for (std::size_t k = 0; k < ld.size(); ++k)
        pos = std::max(pos, std::hypot(double(lf[k].x) - ld[k].x, double(lf[k].y) - ld[k].y));
      const Vec3<double> kd(ld.back().k_x, ld.back().k_y, ld.back().k_theta);
      const Vec3<double> kf(lf.back().k_x, lf.back().k_y, lf.back().k_theta);
      // Relative difference of the final gains (a controller without gains, pure pursuit, logs zeros).
      const double gain = kd.cwiseAbs().maxCoeff() > 0 ? ((kf - kd).cwiseQuotient(kd)).cwiseAbs().maxCoeff()
                                                       : (kf - kd).cwiseAbs().maxCoeff();
      const Weights wd = weights_of(d.controller()), wf = weights_of(f.controller());
      double weight = 0;
      if (wd.W.size() > 0) {
        // Start (after pre-training) and end of the run.
        weight = std::max({relative(w0f.V, w0d.V), relative(w0f.W, w0d.W), relative(wf.V, wd.V),
                           relative(wf.W, wd.W)});
      }
      std::printf("float vs double %-19s %-18s max row position diff %.2e m, final gains %.2e, weights %.2e\n",
                  controller.c_str(), name.c_str(), pos, gain, weight);
      EXPECT_LT(pos, kPositionTolerance) << name << " " << controller;
      EXPECT_LT(gain, kGainTolerance) << name << " " << controller;
      EXPECT_LT(weight, kWeightTolerance) << name << " " << controller;
      worst_pos = std::max(worst_pos, pos);
      worst_gain = std::max(worst_gain, gain);
      worst_weight = std::max(worst_weight, weight);
    }
    std::printf("float vs double %-19s worst: position %.2e m, gains %.2e, weights %.2e\n", controller.c_str(),
                worst_pos, worst_gain, worst_weight);
  }
}

}  // namespace
}  // namespace float_vs_double_test
}  // namespace backstep
