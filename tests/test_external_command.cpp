// ExternalCommandController (external_command.hpp): the wheel loop of the
// NMPC. The command set from outside goes through the same limits and PD
// loop as Kanayama's; a held command says so; bad input faults and leaves
// the rate limiter alone.
#include "test_support.hpp"

#include <algorithm>
#include <limits>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

template <class Scalar>
class ExternalCommand : public ::testing::Test {};
TYPED_TEST_SUITE(ExternalCommand, test::Scalars);

TYPED_TEST(ExternalCommand, CommandGoesThroughTheBaselinesLimitsAndWheelLoop) {
  using S = TypeParam;
  const BacksteppingParams<S> loop;
  ExternalCommandController<S> c(loop, "nmpc");
  EXPECT_STREQ(c.name(), "nmpc");
  PlantState<S> x;
  x << S(1), S(2), S(0.3), S(0.2), S(0.1);
  c.reset(x);
  EXPECT_EQ(c.command(), Vec2<S>(S(0.2), S(0.1)));  // until set: what the robot does now
  ReferenceSample<S> ref;
  ref.pose << S(1.5), S(2), S(0.3);
  // A jump from [0.2, 0.1] to [0.6, 1.0]: the acceleration limits allow
  // 5 · 0.01 and 30 · 0.01 per period (the limiter starts from the measured velocity).
  c.set_command(Vec2<S>(S(0.6), S(1.0)));
  ControlOutput<S> out;
  const Status s = c.step(ref, x, S(0.01), out);
  EXPECT_TRUE(has(s, Status::command_limited));
  EXPECT_FALSE(has(s, Status::command_held));
  EXPECT_NEAR(double(out.command[0]), 0.25, 1e-6);
  EXPECT_NEAR(double(out.command[1]), 0.4, 1e-6);
  // The same torque as the back-stepping core fed the same limited command.
  BacksteppingCore<S> core(loop);
  core.reset(x);
  ControlOutput<S> ref_out;
  const Vec3<S> e = tracking_error(ref.pose, Vec3<S>(x.template head<3>()));
  core.step_from_command(Vec2<S>(S(0.6), S(1.0)), e, x, Vec3<S>::Zero(), S(0.01), ref_out);
  EXPECT_EQ(out.torque, ref_out.torque);
  EXPECT_EQ(out.error, e);
  EXPECT_NEAR(double(out.error[0]), 0.5 * std::cos(0.3), 1e-6);
  // A held command is reported on every step it applies to.
  c.set_command(Vec2<S>(S(0.25), S(0.4)), true);
  EXPECT_TRUE(has(c.step(ref, x, S(0.01), out), Status::command_held));
  EXPECT_TRUE(has(c.step(ref, x, S(0.01), out), Status::command_held));
}

TYPED_TEST(ExternalCommand, BadCommandOrInputFaultsAndChangesNothing) {
  using S = TypeParam;
  ExternalCommandController<S> a(BacksteppingParams<S>{}, "nmpc"), b(BacksteppingParams<S>{}, "nmpc");
  PlantState<S> x;
  x << 0, 0, 0, S(0.3), 0;
  a.reset(x);
  b.reset(x);
  ReferenceSample<S> ref;
  ref.pose << S(0.1), S(0.05), S(0.02);
  ControlOutput<S> oa, ob;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  b.set_command(Vec2<S>(nan, S(0)), true);
  const Status s = b.step(ref, x, S(0.01), ob);
  EXPECT_TRUE(is_fault(s));
  EXPECT_FALSE(has(s, Status::command_held));  // a fault is a fault, not a held command
  EXPECT_TRUE(ob.torque.isZero(0));
  PlantState<S> bad = x;
  bad[3] = nan;
  b.set_command(Vec2<S>(S(0.5), S(0.2)));
  EXPECT_TRUE(is_fault(b.step(ref, bad, S(0.01), ob)));
  EXPECT_TRUE(is_fault(b.step(ref, x, S(0), ob)));
  a.set_command(Vec2<S>(S(0.5), S(0.2)));
  for (int k = 0; k < 5; ++k) {
    a.step(ref, x, S(0.01), oa);
    b.step(ref, x, S(0.01), ob);
    EXPECT_EQ(oa.torque, ob.torque) << k;
    EXPECT_EQ(oa.command, ob.command) << k;
  }
}

/// A planner that asks for [0.3, 0.1] on its even calls and fails on its odd ones.
template <class S>
struct Alternating final : CommandSource<S> {
  int calls = 0;
  PlantState<S> seen = PlantState<S>::Zero();
  bool plan(const ReferenceSample<S>&, const PlantState<S>& measured, Vec2<S>& command) noexcept override {
    seen = measured;
    if (calls++ % 2) return false;
    command = Vec2<S>(S(0.3), S(0.1));
    return true;
  }
};

TYPED_TEST(ExternalCommand, SourceIsAskedWithTheMeasuredStateAndAFailureHolds) {
  using S = TypeParam;
  ExternalCommandController<S> c(BacksteppingParams<S>{}, "nmpc");
  Alternating<S> source;
  PlantState<S> x;
  x << S(1), S(2), S(0.5), S(0.28), S(0.1);
  c.reset(x);
  c.set_source(&source);
  ReferenceSample<S> ref;
  ref.pose << S(1), S(2), S(0.5);
  ControlOutput<S> out;
  Status s = c.step(ref, x, S(0.01), out);
  EXPECT_EQ(source.calls, 1);
  EXPECT_EQ(source.seen, x);
  EXPECT_FALSE(has(s, Status::command_held));
  EXPECT_EQ(c.command(), Vec2<S>(S(0.3), S(0.1)));
  c.set_command(Vec2<S>(S(0.9), S(0.9)));  // overwritten by the next plan, or kept when it fails
  s = c.step(ref, x, S(0.01), out);
  EXPECT_TRUE(has(s, Status::command_held));
  EXPECT_EQ(c.command(), Vec2<S>(S(0.9), S(0.9)));
  // A faulted step does not ask the planner.
  PlantState<S> bad = x;
  bad[0] = std::numeric_limits<S>::quiet_NaN();
  EXPECT_TRUE(is_fault(c.step(ref, bad, S(0.01), out)));
  EXPECT_EQ(source.calls, 2);
  c.set_source(nullptr);
  c.step(ref, x, S(0.01), out);
  EXPECT_EQ(source.calls, 2);
}

TEST(ExternalCommand, FoundInsideTheLatencyCompensation) {
  ScenarioConfig s = paper_scenario("linear");
  s.controller.latency_compensation.delay = 0.05;
  auto c = make_controller<double>(s, "nmpc");
  EXPECT_EQ(dynamic_cast<ExternalCommandController<double>*>(c.get()), nullptr);
  EXPECT_NE(external_command_of(*c), nullptr);
  auto fixed = make_controller<double>(s, "fixed");
  EXPECT_EQ(external_command_of(*fixed), nullptr);
}

TEST(ExternalCommand, MakeControllerBuildsTheNmpcsWheelLoopButTheCliListDoesNot) {
  const ScenarioConfig s = paper_scenario("linear");
  auto c = make_controller<double>(s, "nmpc");
  EXPECT_STREQ(c->name(), "nmpc");
  EXPECT_NE(dynamic_cast<ExternalCommandController<double>*>(c.get()), nullptr);
  const auto& types = controller_types();
  EXPECT_EQ(std::find(types.begin(), types.end(), "nmpc"), types.end());
  EXPECT_NE(std::find(types.begin(), types.end(), "pure-pursuit"), types.end());
}

}  // namespace
}  // namespace backstep
