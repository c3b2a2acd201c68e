// Latency compensation (backstep/latency_compensation.hpp): the command
// history's arcs, the model predictor exact on the nominal robot, and the
// claim: on every paper scenario, with the fixed controller and with
// adaptive-nn, compensation recovers at least half of the position IAE a
// 50 ms measurement delay costs.
#include <gtest/gtest.h>

#include <cmath>

#include "backstep/scenario.hpp"
#include "test_support.hpp"

namespace backstep {
namespace {

TEST(CommandHistory, PredictsAlongTheArcsOfTheLastHorizon) {
  CommandHistory<double, 8> h;
  const Vec2<double> c[4] = {{0.5, 0.1}, {0.6, -0.2}, {0.4, 0.3}, {0.7, 0.0}};
  for (const auto& cmd : c) h.push({cmd, Vec2<double>::Zero(), 0.01});
  const Vec3<double> start(1, 2, 0.3);
  // 25 ms back: half of the second command's period, then the last two.
  Vec3<double> q = integrate_arc(start, c[1], 0.005);
  q = integrate_arc(q, c[2], 0.01);
  q = integrate_arc(q, c[3], 0.01);
  EXPECT_LE((h.predict(start, 0.025) - q).norm(), 1e-15);
  // Beyond the history: all of it.
  q = start;
  for (const auto& cmd : c) q = integrate_arc(q, cmd, 0.01);
  EXPECT_LE((h.predict(start, 1.0) - q).norm(), 1e-15);
  EXPECT_EQ(h.predict(start, 0.0), start);
  // The ring keeps the newest Capacity periods.
  for (int i = 0; i < 20; ++i) h.push({Vec2<double>(1, 0), Vec2<double>::Zero(), 0.01});
  EXPECT_EQ(h.size(), 8);
}

TEST(LatencyCompensation, ModelPredictorIsExactOnTheNominalRobot) {
  // A plant equal to the nominal model, a delayed measurement and the
  // torques since: the prediction is the plant's state now (to RK4's error
  // of one step per period against ten).
  const RobotParams<double> robot;
  PlantParams<double> plant_params_;
  plant_params_.robot = robot;
  const Plant<double> plant(plant_params_);
  LatencyCompensation<double> lc;
  lc.delay = 0.05;
  lc.robot = robot;
  class Recorder final : public Controller<double> {
   public:
    Status step(const ReferenceSample<double>&, const PlantState<double>& m, double, ControlOutput<double>& out) noexcept override {
      seen = m;
      out.torque = torque;
      out.command = Vec2<double>(m[3], m[4]);
      return Status::ok;
    }
    void reset(const PlantState<double>&) noexcept override {}
    const char* name() const noexcept override { return "recorder"; }
    PlantState<double> seen = PlantState<double>::Zero();
    Vec2<double> torque = Vec2<double>::Zero();
  };
  auto inner = std::make_unique<Recorder>();
  Recorder* rec = inner.get();
  LatencyCompensatedController<double> c(std::move(inner), lc);
  PlantState<double> x;
  x << 0, 0, 0.2, 0.3, 0.1;
  c.reset(x);
  std::vector<PlantState<double>, Eigen::aligned_allocator<PlantState<double>>> truth;
  ControlOutput<double> out;
  for (int k = 0; k < 60; ++k) {
    truth.push_back(x);
    const PlantState<double> measured = truth[std::size_t(std::max(0, k - 5))];
    rec->torque = Vec2<double>(1.0 + 0.5 * std::sin(0.3 * k), 0.8 - 0.4 * std::cos(0.2 * k));
    ASSERT_EQ(c.step(ReferenceSample<double>{}, measured, 0.01, out), Status::ok);
    if (k >= 5) {
      EXPECT_LE((rec->seen - x).template tail<2>().cwiseAbs().maxCoeff(), 1e-9) << k;  // RK4, one step per period
      // The pose along arcs of each period's mean velocity: second order in T
      // (1e-6 m over 5 periods at ≈1 m/s² here).
      EXPECT_LE((rec->seen - x).template head<3>().cwiseAbs().maxCoeff(), 3e-6) << k;
    }
    ASSERT_EQ(plant.step(x, rec->torque, k * 0.01, 0.01, 10), Status::ok);
  }
}

double iae(ScenarioConfig s, const std::string& controller) {
  ScenarioRun<double> run(s, controller);
  EXPECT_EQ(run.simulation().run(), 0);
  return run.simulation().metrics().position_iae;
}

TEST(LatencyCompensationClosedLoop, RecoversAtLeastHalfOfWhatA50msDelayCosts) {
  for (const std::string& name : paper_scenario_names()) {
    for (const std::string controller : {"fixed", "adaptive-nn"}) {
      ScenarioConfig s = paper_scenario(name);
      const double ideal = iae(s, controller);
      s.sensors.delay = 0.05;
      const double delayed = iae(s, controller);
      s.controller.latency_compensation.delay = 0.05;
      const double compensated = iae(s, controller);
      s.controller.latency_compensation.predictor = LatencyPredictor::commands;
      const double by_commands = iae(s, controller);
      std::printf("  [latency 50 ms] %-12s %-12s IAE ideal %.3f, delayed %.3f, compensated %.3f (commands %.3f)\n",
                  name.c_str(), controller.c_str(), ideal, delayed, compensated, by_commands);
      EXPECT_GT(delayed, ideal) << name << " " << controller;
      EXPECT_GE(delayed - compensated, 0.5 * (delayed - ideal)) << name << " " << controller;
      EXPECT_GE(delayed - by_commands, 0.5 * (delayed - ideal)) << name << " " << controller << " (commands)";
    }
  }
}

}  // namespace
}  // namespace backstep
