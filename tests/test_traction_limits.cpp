// The traction and tipping limits (backstep/traction_limits.hpp): the
// default robot's range by hand, the support forces against the whole
// robot's moment balance (derived independently, without the motor torque),
// and, in closed loop on the paper's scenarios, every support on the floor
// with controller.limits.physical and a wheelie without it.
#include <gtest/gtest.h>

#include <cmath>

#include "backstep/scenario.hpp"
#include "test_support.hpp"

namespace backstep {
namespace {

constexpr double kG = 9.81;

TEST(TractionLimits, DefaultRobotRangeIsTheHandDerivation) {
  const RobotParams<double> r;
  const TractionLimits<double> t(r);
  const double m = r.total_mass(), mc = r.chassis_mass, d = r.com_offset, c = r.caster_offset;
  const double R = r.wheel_radius, mu = r.friction_coefficient;
  const double Mv = m + 2 * r.wheel_spin_inertia / (R * R);
  const TorqueSumRange<double> range = t.range(0.0);
  // Forward: the caster lifts at m_c g d (the centre of mass at axle height).
  EXPECT_NEAR(range.hi, mc * kG * d, 1e-12);
  // Braking unloads the wheels onto the caster until they slip:
  // −m τ/(R M_v) = μ (m g − (m_c g d − τ)/c).
  EXPECT_NEAR(range.lo, -mu * (m * kG - mc * kG * d / c) / (m / (R * Mv) + mu / c), 1e-12);
  EXPECT_NEAR(range.hi, 8.34, 0.01);
  EXPECT_NEAR(range.lo, -8.53, 0.01);
}

TEST(TractionLimits, ForcesAgreeWithTheWholeRobotMomentBalance) {
  test::Rng rng(5);
  for (int i = 0; i < 500; ++i) {
    RobotParams<double> r;
    r.chassis_mass = rng.uniform(5, 40);
    r.com_offset = rng.uniform(0.0, 0.15);
    r.caster_offset = rng.uniform(0.2, 0.4);
    r.com_height = rng.uniform(-0.05, 0.3);
    const TractionLimits<double> t(r);
    const double omega = rng.uniform(-3, 3), v_dot = rng.uniform(-4, 4);
    // The torque that gives v̇ at ω (wheels: τ = R F + 2 I_w v̇ / R; F from Newton–Euler).
    const double F = r.total_mass() * v_dot - r.chassis_mass * r.com_offset * omega * omega;
    const double tau = r.wheel_radius * F + 2 * r.wheel_spin_inertia * v_dot / r.wheel_radius;
    const SupportForces<double> f = t.forces(tau, omega, v_dot);
    // Moments of the whole robot about the wheels' contact line (D'Alembert):
    // c N_c = m_c g d − m_c a_C (R + h) − 2 m_w v̇ R − 2 I_w v̇ / R.
    const double a_C = v_dot - r.com_offset * omega * omega;
    const double caster = (r.chassis_mass * kG * r.com_offset - r.chassis_mass * a_C * (r.wheel_radius + r.com_height) -
                           2 * r.wheel_mass * v_dot * r.wheel_radius - 2 * r.wheel_spin_inertia * v_dot / r.wheel_radius) /
                          r.caster_offset;
    EXPECT_NEAR(f.caster_normal, caster, 1e-9 * (1 + std::abs(caster)));
    EXPECT_NEAR(f.wheel_normal, r.total_mass() * kG - caster, 1e-9 * (1 + std::abs(caster)));
    EXPECT_NEAR(f.traction, F, 1e-9 * (1 + std::abs(F)));
  }
}

TEST(TractionLimits, TheRangeIsWhereEveryConstraintHolds) {
  RobotParams<double> r;
  r.com_height = 0.2;  // the inertial force now tips too
  const TractionLimits<double> t(r);
  for (const double omega : {0.0, 1.0, -2.5}) {
    const TorqueSumRange<double> range = t.range(omega);
    ASSERT_LT(range.lo, range.hi);
    const auto holds = [&](double tau) {
      const SupportForces<double> f = t.forces(tau, omega, t.forward_acceleration(tau, omega));
      const double eps = 1e-9;
      return f.caster_normal >= -eps && f.wheel_normal >= -eps &&
             std::abs(f.traction) <= r.friction_coefficient * f.wheel_normal + eps;
    };
    for (int k = 0; k <= 20; ++k) EXPECT_TRUE(holds(range.lo + (range.hi - range.lo) * k / 20)) << omega << " " << k;
    EXPECT_FALSE(holds(range.hi + 1e-3));
    EXPECT_FALSE(holds(range.lo - 1e-3));
  }
}

TEST(TractionLimits, ARobotThatCannotStandIsRejected) {
  RobotParams<double> r;
  r.caster_offset = -0.2;  // behind the axle, the centre of mass ahead: it tips forward at rest
  EXPECT_THROW(TractionLimits<double>{r}, InvalidParameter);
  r.caster_offset = 0.03;  // ahead, but short of the centre of mass
  EXPECT_THROW(TractionLimits<double>{r}, InvalidParameter);
}

TEST(TractionLimits, ClippingKeepsTheRatio) {
  bool limited = false;
  const TorqueSumRange<double> range{-4, 3};
  const Vec2<double> tau = limit_torque_sum(Vec2<double>(4, 2), range, &limited);
  EXPECT_TRUE(limited);
  EXPECT_NEAR(tau.sum(), 3, 1e-12);
  EXPECT_NEAR(tau[0] / tau[1], 2, 1e-12);
  EXPECT_EQ(limit_torque_sum(Vec2<double>(1, 1), range, &limited), Vec2<double>(1, 1));
  EXPECT_FALSE(limited);
}

// A turn on the spot asks for a torque difference with no sum: the sum's
// range lets it through, each wheel's share of the traction does not.
TEST(TractionLimits, EachWheelKeepsWithinItsShareOfTheTraction) {
  const RobotParams<double> r;
  const double m = r.total_mass(), mc = r.chassis_mass, d = r.com_offset, c = r.caster_offset;
  // At rest: N_w = m g − m_c g d / c, half of it on each wheel.
  const double by_hand = r.friction_coefficient * r.wheel_radius * (m * kG - mc * kG * d / c) / 2;
  const TractionLimits<double> t(r);
  EXPECT_NEAR(t.wheel_torque_limit(0.0, 0.0), by_hand, 1e-12);
  EXPECT_NEAR(t.wheel_torque_limit(5.0, 0.0), by_hand, 1e-12);   // pushing loads the wheels: the rest's bound holds
  EXPECT_LT(t.wheel_torque_limit(-5.0, 0.0), by_hand);           // braking unloads them
  PhysicalLimits<double> p;
  p.enabled = true;
  PhysicalLimiter<double> limiter(p);
  limiter.acceleration_range(0.0);
  Status st = Status::ok;
  const Vec2<double> turn = limiter.clip(Vec2<double>(2 * by_hand, -2 * by_hand), st);
  EXPECT_TRUE(has(st, Status::traction_limited));
  EXPECT_NEAR(turn[0], by_hand, 1e-12);
  EXPECT_NEAR(turn[1], -by_hand, 1e-12);
  const Vec2<double> curve = limiter.clip(Vec2<double>(3 * by_hand, by_hand), st);
  EXPECT_NEAR(curve[0] / curve[1], 3, 1e-12);  // the curvature is kept
  EXPECT_LE(std::max(std::abs(curve[0]), std::abs(curve[1])), t.wheel_torque_limit(curve.sum(), 0.0));
  st = Status::ok;
  EXPECT_EQ(limiter.clip(Vec2<double>(0.5, -0.5), st), Vec2<double>(0.5, -0.5));
  EXPECT_EQ(st, Status::ok);
}

/// The lowest caster normal force over a run and the highest traction use
/// |F| / (μ N_w), from the plant's own accelerations at each row.
struct Support {
  double min_caster = 1e300, max_traction_use = 0, max_wheel_use = 0, iae = 0;
  long faults = 0;
};

Support run_supports(const ScenarioConfig& s, const std::string& controller) {
  ScenarioRun<double> run(s, controller);
  Support out;
  out.faults = run.simulation().run();
  const TractionLimits<double> t(s.plant.robot);
  for (const LogRow<double>& row : run.simulation().log()) {
    PlantState<double> x;
    x << row.x, row.y, row.theta, row.v, row.omega;
    const Vec2<double> tau(row.tau_r_applied, row.tau_l_applied);
    const double v_dot = run.plant().derivative(row.t, x, tau)[3];
    const SupportForces<double> f = t.forces(tau.sum(), row.omega, v_dot);
    out.min_caster = std::min(out.min_caster, f.caster_normal);
    const double mu = s.plant.robot.friction_coefficient;
    out.max_traction_use = std::max(out.max_traction_use, std::abs(f.traction) / (mu * f.wheel_normal));
    // Each wheel's torque against its half of the wheels' traction.
    const double wheel_share = mu * s.plant.robot.wheel_radius * f.wheel_normal / 2;
    out.max_wheel_use = std::max(out.max_wheel_use, tau.cwiseAbs().maxCoeff() / wheel_share);
  }
  out.iae = run.simulation().metrics().position_iae;
  return out;
}

TEST(TractionLimitsClosedLoop, PhysicalLimitsKeepEverySupportOnTheFloor) {
  for (const std::string& name : paper_scenario_names()) {
    for (const std::string& controller : controller_types()) {
      ScenarioConfig s = paper_scenario(name);
      s.controller.pretrain = controller == "adaptive-nn";
      const Support free = run_supports(s, controller);
      // Without the limits the start of every paper run pops a wheelie.
      EXPECT_LT(free.min_caster, 0.0) << name << " " << controller;
      s.controller.backstepping.physical.enabled = true;
      const Support limited = run_supports(s, controller);
      EXPECT_EQ(limited.faults, 0);
      // Every support stays on the floor and no wheel slips (at the sample
      // instants the limit was computed for; N_c is ≈ 40 N at rest).
      EXPECT_GE(limited.min_caster, -1e-6) << name << " " << controller;
      EXPECT_LE(limited.max_traction_use, 1 + 1e-9) << name << " " << controller;
      EXPECT_LE(limited.max_wheel_use, 1 + 1e-9) << name << " " << controller;
      // The rectangle's corners ask one wheel for more than its traction.
      if (name == "rectangular") { EXPECT_GT(free.max_wheel_use, 1.0) << controller; }
      // And the robot still tracks: the cost in position IAE stays bounded.
      EXPECT_LT(limited.iae, 1.5 * free.iae) << name << " " << controller;
      std::printf("  [physical limits] %-12s %-19s min N_c %7.2f -> %6.2f N, IAE %.3f -> %.3f m s\n", name.c_str(),
                  controller.c_str(), free.min_caster, limited.min_caster, free.iae, limited.iae);
    }
  }
}

// With controller.limits.physical on, every period's command rate
// (v_c,k − v_c,k−1)/T stays within the v̇_c range the nominal robot's supports
// allow at the measured turn rate (PhysicalLimiter::acceleration_range), as
// well as within ±accel_max: the bound is applied before the torque loop,
// not left to the torque clip. At rest the default robot's range is
// [−4.85, 4.74] m/s² (braking, the wheels slip; forward, the caster lifts),
// within accel_max = 5: every start is bounded by it.
TEST(TractionLimitsClosedLoop, TheCommandRateStaysInThePhysicalRangeEveryPeriod) {
  for (const std::string& name : paper_scenario_names()) {
    for (const std::string& controller : controller_types()) {
      ScenarioConfig s = paper_scenario(name);
      s.controller.pretrain = controller == "adaptive-nn";
      s.controller.backstepping.physical.enabled = true;
      ScenarioRun<double> run(s, controller);
      EXPECT_EQ(run.simulation().run(), 0);
      PhysicalLimiter<double> limiter(s.controller.backstepping.physical);
      const double a_max = s.controller.backstepping.limits.accel_max, T = s.control_period;
      const auto& log = run.simulation().log();
      double previous = log.front().v_m;  // the controller starts from the measured velocity
      int outside = 0, at_physical_limit = 0;
      for (const LogRow<double>& row : log) {
        const Vec2<double> range = limiter.acceleration_range(row.omega_m);
        const double lo = std::max(range[0], -a_max), hi = std::min(range[1], a_max);
        const double rate = (row.v_c - previous) / T, tol = 1e-9 * (1 + std::abs(rate));
        previous = row.v_c;
        if (lo > hi) continue;  // a turn no torque survives: the range shrinks to a point (not in these runs)
        outside += rate > hi + tol || rate < lo - tol;
        at_physical_limit += (hi < a_max && rate > hi - tol) || (lo > -a_max && rate < lo + tol);
      }
      EXPECT_EQ(outside, 0) << name << " " << controller;
      EXPECT_GT(at_physical_limit, 0) << name << " " << controller;  // the range, not accel_max, limited
    }
  }
}

}  // namespace
}  // namespace backstep
