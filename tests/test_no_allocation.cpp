#include "test_support.hpp"

#include <vector>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

template <class Scalar>
class NoAllocation : public ::testing::Test {};
TYPED_TEST_SUITE(NoAllocation, test::Scalars);

// The guard is live: the counting operator new sees an allocation.
TEST(NoAllocationGuard, CountsAnAllocation) {
  test::NoAllocationScope guard;
  const std::vector<int> buffer(8);
  test::keep_alive(buffer.data());
  EXPECT_EQ(guard.allocations(), 1);
}

TYPED_TEST(NoAllocation, CoreStepsAllocateNothing) {
  using S = TypeParam;
  const Plant<S> plant;
  PlantParams<S> disturbed;
  disturbed.disturbance.amplitude = Vec2<S>(S(0.5), S(0.5));
  disturbed.disturbance.frequency = S(1);
  const Plant<S> disturbed_plant(disturbed);
  KanayamaController<S> kin;
  WheelPd<S> pd;
  const CircularTrajectory<S> circle;
  ScenarioRun<S> run(paper_scenario("rectangular"));  // waypoint trajectory: binary search in sample()
  PlantState<S> s = PlantState<S>::Zero();
  KanayamaOutput<S> ko;
  WheelPdOutput<S> po;
  test::NoAllocationScope guard;
  for (int k = 0; k < 100; ++k) {
    const auto ref = circle.sample(S(k) * S(0.01));
    kin.step(ref, s.template head<3>(), KanayamaGains<S>{}, S(0.01), ko);
    pd.step(Vec2<S>(S(1), S(2)), Vec2<S>::Zero(), S(0.01), po);
    plant.step(s, po.torque, S(0), S(0.01), 10);
    PlantState<S> sd = s;
    disturbed_plant.step(sd, po.torque, S(k) * S(0.01), S(0.01), 10);
    (void)lagrange::acceleration(plant.params().robot, plant.params().friction, s[2],
                                 Vec2<S>(s.template tail<2>()), po.torque);
    (void)newton_euler::acceleration(plant.params().robot, plant.params().friction,
                                     Vec2<S>(s.template tail<2>()), po.torque);
  }
  for (int k = 0; k < 500; ++k) run.simulation().step();  // the whole loop with its log
  EXPECT_EQ(guard.allocations(), 0);
}

TYPED_TEST(NoAllocation, EveryControllerStepAllocatesNothing) {
  using S = TypeParam;
  for (const std::string& type : controller_types()) {
    ScenarioRun<S> run(paper_scenario("circular"), type);
    for (int k = 0; k < 10; ++k) run.simulation().step();  // warm up outside the guard
    test::NoAllocationScope guard;
    for (int k = 0; k < 1000; ++k) run.simulation().step();
    EXPECT_EQ(guard.allocations(), 0) << type;
  }
}

// The real loop: every sensor imperfection, the motors, torque noise and a
// step, the physical limits, latency compensation and the pose filter on.
TYPED_TEST(NoAllocation, TheRealLoopAllocatesNothing) {
  using S = TypeParam;
  for (const std::string& type : controller_types()) {
    ScenarioConfig c = paper_scenario("circular");
    c.sensors.feedback = Feedback::odometry;
    c.sensors.encoder_ticks_per_rev = 1024;
    c.sensors.pose_noise = Vec3<double>(0.005, 0.005, 0.01);
    c.sensors.velocity_noise = Vec2<double>(0.02, 0.02);
    c.sensors.delay = 0.05;
    c.sensors.dropout = 0.05;
    c.sensors.blackout = Vec2<double>(0.3, 0.4);
    c.plant.actuator.time_constant = 0.02;
    c.plant.actuator.stall_torque = 6;
    c.plant.actuator.no_load_speed = 15;
    c.plant.disturbance.noise = Vec2<double>(0.1, 0.1);
    c.plant.disturbance.step_time = 0.2;
    c.plant.disturbance.step_duration = 0.5;
    c.plant.disturbance.step_torque = Vec2<double>(0.5, -0.5);
    c.controller.backstepping.physical.enabled = true;
    c.controller.latency_compensation.delay = 0.05;
    c.controller.pose_filter.time_constant = 0.05;
    ScenarioRun<S> run(c, type);
    for (int k = 0; k < 10; ++k) run.simulation().step();
    test::NoAllocationScope guard;
    for (int k = 0; k < 1000; ++k) run.simulation().step();
    EXPECT_EQ(guard.allocations(), 0) << type;
  }
}

}  // namespace
}  // namespace backstep
