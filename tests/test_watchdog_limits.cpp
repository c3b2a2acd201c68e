// The watchdog's brake within controller.limits.physical (issue 28's
// reproducer): blacked out at 1.3 m/s on a straight line, every controller
// used to brake at a summed torque of -8.79 N m where the default robot's
// supports carry -8.53 N m. With the limits on, each braking period's summed
// torque lies in the TractionLimits range at the measured turn rate and each
// wheel within its share of the traction; the robot still comes to rest, in
// the distance of the deceleration those torques allow (not accel_max's).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "backstep/scenario.hpp"

namespace backstep {
namespace {

ScenarioConfig fast_blackout(bool physical) {
  ScenarioConfig s = paper_scenario("linear");
  s.name = "fast_blackout";
  s.trajectory.heading = 0.3;
  s.trajectory.speed = 1.3;
  s.initial_pose << 0, 0, 0.3;
  s.initial_velocity << 1.3, 0;
  s.duration = 8;
  s.sensors.blackout << 5.2, 6.4;
  s.controller.watchdog_timeout = 0.1;
  s.controller.backstepping.physical.enabled = physical;
  return s;
}

struct Brake {
  double v_start = -1;     // v at the first braking period [m/s]
  double path = 0;         // travelled while braking or holding [m]
  double worst_sum = 0;    // most negative summed torque while braking [N m]
  int periods = 0;         // braking periods
  bool traction_limited = false, holding = false;
};

template <class Check>
Brake brake_of(const ScenarioConfig& s, const std::string& type, Check check) {
  ScenarioRun<double> run(s, type);
  run.simulation().run();
  const auto& log = run.simulation().log();
  Brake b;
  for (std::size_t k = 1; k < log.size(); ++k) {
    const auto& row = log[k - 1];
    const Status st = Status(unsigned(row.status));
    if (!has(st, Status::watchdog_braking) && !has(st, Status::watchdog_holding)) continue;
    if (has(st, Status::watchdog_holding)) b.holding = true;
    if (has(st, Status::watchdog_braking)) {
      if (b.v_start < 0) b.v_start = row.v;
      ++b.periods;
      b.worst_sum = std::min(b.worst_sum, row.tau_r + row.tau_l);
      b.traction_limited = b.traction_limited || has(st, Status::traction_limited);
      check(row);
    }
    b.path += std::hypot(log[k].x - row.x, log[k].y - row.y);
  }
  return b;
}

TEST(WatchdogLimits, TheBrakeKeepsToTheSupportsLimits) {
  const ScenarioConfig s = fast_blackout(true);
  const TractionLimits<double> limits(s.robot);
  for (const std::string& type : controller_types()) {
    const Brake b = brake_of(s, type, [&](const LogRow<double>& row) {
      // At the true turn rate; the brake works at its estimate of it, which differs by a few mrad/s on
      // this line: the range moves by m_c d omega^2, far below the 1e-3 N m allowed.
      const TorqueSumRange<double> range = limits.range(row.omega);
      const double sum = row.tau_r + row.tau_l;
      EXPECT_GE(sum, range.lo - 1e-3) << type << " t = " << row.t;
      EXPECT_LE(sum, range.hi + 1e-3) << type << " t = " << row.t;
      const double wheel = limits.wheel_torque_limit(sum, row.omega);
      EXPECT_LE(std::max(std::abs(row.tau_r), std::abs(row.tau_l)), wheel + 1e-3) << type << " t = " << row.t;
    });
    ASSERT_GT(b.v_start, 1.0) << type;
    EXPECT_TRUE(b.traction_limited) << type << ": accel_max asks more than the supports carry at 1.3 m/s";
    EXPECT_TRUE(b.holding) << type << ": comes to rest";
    // The deceleration the supports allow braking straight (ω ≈ 0): v̇ at the range's lower end.
    const double a = -limits.forward_acceleration(limits.range(0.0).lo, 0.0);
    ASSERT_LT(a, s.controller.backstepping.limits.accel_max);
    const double T = s.control_period;
    EXPECT_NEAR(b.path, b.v_start * b.v_start / (2 * a), 0.02 * b.v_start * b.v_start / (2 * a) + b.v_start * T)
        << type;
  }
}

TEST(WatchdogLimits, WithoutTheLimitsTheBrakeAsksMoreThanTheSupportsCarry) {
  // The defect as it was, so the test above is not vacuous: accel_max's torque
  // is below the range's lower end at 1.3 m/s.
  const ScenarioConfig s = fast_blackout(false);
  const TractionLimits<double> limits(s.robot);
  const Brake b = brake_of(s, "fixed", [](const LogRow<double>&) {});
  ASSERT_GT(b.periods, 0);
  EXPECT_LT(b.worst_sum, limits.range(0.0).lo - 0.1);
  EXPECT_FALSE(b.traction_limited);
}

}  // namespace
}  // namespace backstep
