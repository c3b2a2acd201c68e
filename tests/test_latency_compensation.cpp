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

// An open-loop controller: outputs the torque it is given and records the
// (predicted) state it was handed.
template <class S>
class Recorder final : public Controller<S> {
 public:
  Status step(const ReferenceSample<S>&, const PlantState<S>& m, S, ControlOutput<S>& out) noexcept override {
    seen = m;
    out.torque = torque;
    out.command = Vec2<S>(m[3], m[4]);
    return Status::ok;
  }
  void reset(const PlantState<S>&) noexcept override {}
  const char* name() const noexcept override { return "recorder"; }
  PlantState<S> seen = PlantState<S>::Zero();
  Vec2<S> torque = Vec2<S>::Zero();
};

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
  auto inner = std::make_unique<Recorder<double>>();
  Recorder<double>* rec = inner.get();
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

template <class Scalar>
class LatencyCorrection : public ::testing::Test {};
TYPED_TEST_SUITE(LatencyCorrection, test::Scalars);

// The `model` predictor on a robot the model does not know (circular_mismatch's:
// 30 % heavier, viscous wheel friction, a torque bias): the model alone
// predicts the velocity over the delay with a persistent error; its
// correction (the filtered error of its own past predictions against the
// measurements that arrive) removes that bias. Over the last 3 s of 4 s of
// a slowly varying torque (τ = 0.1 s, the filter has long settled), the
// corrected prediction's mean error is at most a fifth of the uncorrected
// one's, and its RMS error at most half, in v and in ω.
TYPED_TEST(LatencyCorrection, ModelErrorCorrectionRemovesThePredictionBiasOnAMismatchedRobot) {
  using S = TypeParam;
  const ScenarioConfig mismatch = paper_scenario("circular_mismatch");
  const Plant<S> plant(plant_params<S>(mismatch));
  LatencyCompensation<S> lc;
  lc.delay = S(0.05);
  lc.robot = detail::cast_robot<S>(mismatch.robot);  // the nominal robot
  auto inner = std::make_unique<Recorder<S>>();
  Recorder<S>* rec = inner.get();
  LatencyCompensatedController<S> c(std::move(inner), lc);
  PlantState<S> x;
  x << S(0), S(0), S(0.2), S(0.3), S(0.1);
  c.reset(x);
  std::vector<PlantState<S>, Eigen::aligned_allocator<PlantState<S>>> truth;
  ControlOutput<S> out;
  const S T = S(0.01);
  Vec2<double> sum_corrected = Vec2<double>::Zero(), sum_model = Vec2<double>::Zero();
  Vec2<double> sq_corrected = Vec2<double>::Zero(), sq_model = Vec2<double>::Zero();
  int n = 0;
  for (int k = 0; k < 400; ++k) {
    truth.push_back(x);
    const PlantState<S> measured = truth[std::size_t(std::max(0, k - 5))];
    rec->torque = Vec2<S>(S(1.0 + 0.5 * std::sin(0.03 * k)), S(0.9 - 0.4 * std::cos(0.02 * k)));
    const Vec2<S> uncorrected = c.predict(measured).template tail<2>();  // what step() predicts before correcting
    ASSERT_EQ(c.step(ReferenceSample<S>{}, measured, T, out), Status::ok);
    if (k >= 100) {
      const Vec2<double> now = x.template tail<2>().template cast<double>();
      const Vec2<double> ec = rec->seen.template tail<2>().template cast<double>() - now;
      const Vec2<double> em = uncorrected.template cast<double>() - now;
      sum_corrected += ec, sum_model += em;
      sq_corrected += ec.cwiseAbs2(), sq_model += em.cwiseAbs2();
      ++n;
    }
    ASSERT_EQ(plant.step(x, rec->torque, S(k) * T, T, 10), Status::ok);
  }
  for (int i = 0; i < 2; ++i) {
    const double bias_model = std::abs(sum_model[i] / n), bias_corrected = std::abs(sum_corrected[i] / n);
    const double rms_model = std::sqrt(sq_model[i] / n), rms_corrected = std::sqrt(sq_corrected[i] / n);
    std::printf("  [latency correction] %s: mean error %.2e -> %.2e, RMS %.2e -> %.2e\n", i ? "omega" : "v",
                bias_model, bias_corrected, rms_model, rms_corrected);
    EXPECT_GT(bias_model, 1e-3) << i;  // the mismatch does bias the model's prediction
    EXPECT_LE(bias_corrected, 0.2 * bias_model) << i;
    EXPECT_LE(rms_corrected, 0.5 * rms_model) << i;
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
