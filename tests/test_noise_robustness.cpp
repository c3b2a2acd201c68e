// What the library does about measurement noise: the tuner's and the
// direct model's dead zones as documented, the pose filter's averaging, and
// the claims: with pose noise 5 mm / 0.01 rad and velocity noise 0.02, the
// noise-robust settings keep every adapted gain within 10 % of where it
// settles without noise; and no run under any of the real loop's
// imperfections produces a NaN or diverges, dropout runs included.
#include <gtest/gtest.h>

#include <cmath>

#include "backstep/scenario.hpp"
#include "test_support.hpp"

namespace backstep {
namespace {

TEST(TunerDeadZone, ScalesTheStepByOneMinusOneOverRho) {
  GainTunerParams<double> p;
  p.min_damping = 0;  // the projection would move K_θ on its own
  GainTuner<double> plain(p), zoned(p);
  p.dead_zone = Vec2<double>(0.02, 0.04);
  zoned = GainTuner<double>(p);
  const Mat32<double> G = kinematic_sensitivity(0.01);
  for (const double scale : {0.5, 2.0, 5.0}) {
    const Vec3<double> e = scale * Vec3<double>(0.006, 0.016, 0.024);  // ρ = scale (0.02² + 0.024²/0.04²)^½ / ...
    const double rho = std::hypot(std::hypot(e[0], e[1]) / 0.02, e[2] / 0.04);
    const Mat23<double> D = command_gain_sensitivity(e, 0.5);
    const Vec3<double> before = plain.gain_vector();
    plain.step(e, G, D, 0.01);
    zoned.step(e, G, D, 0.01);
    const Vec3<double> full = plain.gain_vector() - before, got = zoned.gain_vector() - before;
    const double expected = rho > 1 ? 1 - 1 / rho : 0;
    for (int i = 1; i < 3; ++i) EXPECT_NEAR(got[i], expected * full[i], 1e-12 * (1 + std::abs(full[i]))) << scale;
    plain.reset(KanayamaGains<double>{});
    zoned.reset(KanayamaGains<double>{});
  }
}

TEST(DirectModelDeadZone, ScalesLearningByOneMinusOneOverRho) {
  // One observed period, three identical models: without a zone, with a
  // zone twice the error's size (inside: no weight moves) and with one half
  // its size (ρ = 2: the SGD step at half the rate).
  DirectModelParams<double> p;
  p.warmup_periods = 0;
  PlantState<double> x, y;
  x << 0, 0, 0.2, 0.5, 0.1;
  y << 0.004, 0.001, 0.201, 0.5, 0.1;
  const auto observe = [&](const Vec3<double>& zone, Vec3<double>* error) {
    DirectModelParams<double> q = p;
    q.dead_zone = zone;
    DirectModel<double> m(q);
    m.record_command(Vec2<double>(0.5, 0.1), x);
    EXPECT_EQ(m.observe(y, 0.01), Status::ok);
    if (error) *error = m.last_increment_error();
    return m.net().W();
  };
  const DirectModel<double> fresh(p);
  Vec3<double> e;
  const auto W_plain = observe(Vec3<double>::Zero(), &e);
  ASSERT_GT(e.cwiseAbs().minCoeff(), 0);
  const double root3 = std::sqrt(3.0);
  EXPECT_EQ(observe(2 * root3 * e.cwiseAbs(), nullptr), fresh.net().W());               // ρ = 1/2: inside
  const auto W_half = observe(root3 / 2 * e.cwiseAbs(), nullptr);                       // ρ = 2: half the step
  EXPECT_LE(((W_half - fresh.net().W()) - 0.5 * (W_plain - fresh.net().W())).cwiseAbs().maxCoeff(), 1e-14);
}

/// Where K_y and K_θ settle: their mean over the last 20 % of the run.
Vec2<double> settled_gains(const ScenarioConfig& s, const std::string& controller) {
  ScenarioRun<double> run(s, controller);
  EXPECT_EQ(run.simulation().run(), 0);
  const auto& log = run.simulation().log();
  Vec2<double> sum = Vec2<double>::Zero();
  const std::size_t from = log.size() * 8 / 10;
  for (std::size_t i = from; i < log.size(); ++i) sum += Vec2<double>(log[i].k_y, log[i].k_theta);
  return sum / double(log.size() - from);
}

ScenarioConfig with_noise(ScenarioConfig s) {
  s.sensors.pose_noise = Vec3<double>(0.005, 0.005, 0.01);
  s.sensors.velocity_noise = Vec2<double>(0.02, 0.02);
  return s;
}

/// The noise-robust settings of the README: the pose filter (τ = 50 ms)
/// for every controller, and for adaptive-nn the learning dead zone
/// (5 √2 σ of an increment: noise no longer teaches the network).
ScenarioConfig noise_robust(ScenarioConfig s) {
  s.controller.pose_filter.time_constant = 0.05;
  s.controller.direct_model.dead_zone = Vec3<double>(0.035, 0.035, 0.07);
  return s;
}

TEST(PoseFilter, AveragesTheFixWithoutLaggingTheMotion) {
  // A robot on a constant arc, its pose fix noisy: the filtered pose has a
  // fraction of the noise, and no bias (the motion is predicted, not lagged).
  ScenarioConfig s = paper_scenario("circular");
  s.controller.pose_filter.time_constant = 0.05;
  class Probe final : public Controller<double> {
   public:
    Status step(const ReferenceSample<double>&, const PlantState<double>& m, double, ControlOutput<double>&) noexcept override {
      seen = m;
      return Status::ok;
    }
    void reset(const PlantState<double>&) noexcept override {}
    const char* name() const noexcept override { return "probe"; }
    PlantState<double> seen = PlantState<double>::Zero();
  };
  auto inner = std::make_unique<Probe>();
  Probe* probe = inner.get();
  PoseFilteredController<double> f(std::move(inner), PoseFilterParams<double>{0.05});
  PlantState<double> x;
  x << 0, 0, 0, 0.5, 0.2;
  f.reset(x);
  test::Rng rng(3);
  double raw2 = 0, filtered2 = 0, bias = 0;
  ControlOutput<double> out;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    x.head<3>() = integrate_arc(Vec3<double>(x.head<3>()), Vec2<double>(0.5, 0.2), 0.01);
    PlantState<double> m = x;
    const double noise = 0.005 * std::sqrt(-2 * std::log(rng.uniform(1e-12, 1))) * std::cos(rng.uniform(0, 6.283185307179586));
    m[1] += noise;
    f.step(ReferenceSample<double>{}, m, 0.01, out);
    // The lateral error in the robot's frame, filtered and raw.
    const double e = -std::sin(x[2]) * (probe->seen[0] - x[0]) + std::cos(x[2]) * (probe->seen[1] - x[1]);
    const double r = -std::sin(x[2]) * (m[0] - x[0]) + std::cos(x[2]) * (m[1] - x[1]);
    if (k > 100) filtered2 += e * e, raw2 += r * r, bias += e;
  }
  const double alpha = 0.01 / 0.06;
  // A first-order filter of white noise keeps √(α / (2 − α)) of it.
  EXPECT_NEAR(std::sqrt(filtered2 / raw2), std::sqrt(alpha / (2 - alpha)), 0.03);
  EXPECT_LT(std::abs(bias / (n - 101)), 2e-4);
}

TEST(NoiseRobustness, AdaptedGainsStayWithinTenPercentOfTheirNoiselessValues) {
  std::vector<std::string> names = paper_scenario_names();
  names.push_back("circular_mismatch");
  for (const std::string& name : names) {
    for (const std::string controller : {"adaptive-exact", "adaptive-nn"}) {
      const ScenarioConfig s = paper_scenario(name);
      const Vec2<double> clean = settled_gains(s, controller);
      const Vec2<double> plain = settled_gains(with_noise(s), controller);
      const Vec2<double> robust = settled_gains(noise_robust(with_noise(s)), controller);
      std::printf("  [noise] %-18s %-15s K_y %.1f: noisy %.1f, robust %.1f; K_theta %.1f: noisy %.1f, robust %.1f\n",
                  name.c_str(), controller.c_str(), clean[0], plain[0], robust[0], clean[1], plain[1], robust[1]);
      for (int i = 0; i < 2; ++i)
        EXPECT_LE(std::abs(robust[i] - clean[i]), 0.10 * clean[i]) << name << " " << controller << " gain " << i;
    }
  }
}

TEST(NoiseRobustness, NoImperfectionMakesANanOrDiverges) {
  std::vector<std::string> names = paper_scenario_names();
  names.push_back("circular_mismatch");
  const auto conditions = [](ScenarioConfig s, int c) {
    switch (c) {
      case 0: s.sensors.feedback = Feedback::odometry, s.sensors.encoder_ticks_per_rev = 1024; break;
      case 1: s = with_noise(s); break;
      case 2: s.sensors.delay = 0.05; break;
      case 3: s.sensors.delay = 0.05, s.controller.latency_compensation.delay = 0.05; break;
      case 4: s.plant.actuator.time_constant = 0.02; break;
      case 5: s.plant.actuator.stall_torque = 6, s.plant.actuator.no_load_speed = 15; break;
      case 6: s.sensors.dropout = 0.05; break;
    }
    return s;
  };
  // The true position error at the end of a run, and whether every state and torque stayed finite.
  const auto final_error_of = [](ScenarioRun<double>& run, bool& finite) {
    finite = true;
    double final_error = 0;
    for (const LogRow<double>& r : run.simulation().log()) {
      finite = finite && std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.theta) && std::isfinite(r.v) &&
               std::isfinite(r.omega) && std::isfinite(r.tau_r) && std::isfinite(r.tau_l);
      final_error = Simulation<double>::true_error(r).template head<2>().norm();
    }
    return final_error;
  };
  for (const std::string& name : names) {
    for (const std::string& controller : controller_types()) {
      ScenarioRun<double> ideal(paper_scenario(name), controller);
      ideal.simulation().run();
      bool ideal_finite = true;
      const double ideal_error = final_error_of(ideal, ideal_finite);
      for (int c = 0; c < 7; ++c) {
        ScenarioRun<double> run(conditions(paper_scenario(name), c), controller);
        const long faults = run.simulation().run();
        bool finite = true;
        const double final_error = final_error_of(run, finite);
        EXPECT_TRUE(finite) << name << " " << controller << " condition " << c;
        // Converged: the true error at the end is within 0.1 m of where the
        // ideal loop ends (the rectangle's last corner leaves 4.5 cm for the
        // back-stepping controllers, pure pursuit cuts it by 19 cm).
        EXPECT_LT(final_error, ideal_error + 0.1) << name << " " << controller << " condition " << c;
        if (c == 6) {
          EXPECT_GT(faults, 0) << "dropout lost no measurement";
        }
      }
    }
  }
}

}  // namespace
}  // namespace backstep
