#include "test_support.hpp"

#include "backstep/dynamics.hpp"
#include "backstep/plant.hpp"

namespace backstep {
namespace {

template <class Scalar>
class Dynamics : public ::testing::Test {};
TYPED_TEST_SUITE(Dynamics, test::Scalars);

template <class S>
RobotParams<S> random_robot(test::Rng& rng) {
  RobotParams<S> p;
  p.chassis_mass = S(rng.uniform(2, 60));
  p.chassis_inertia = S(rng.uniform(0.05, 3));
  p.wheel_mass = S(rng.uniform(0.1, 3));
  p.wheel_radius = S(rng.uniform(0.03, 0.3));
  p.half_track = S(rng.uniform(0.1, 0.6));
  p.com_offset = S(rng.uniform(-0.2, 0.2));
  // A physically possible wheel: I_w ≤ m_w R², I_w ≤ 2 I_m.
  p.wheel_spin_inertia = S(rng.uniform(0.2, 0.5)) * p.wheel_mass * p.wheel_radius * p.wheel_radius;
  p.wheel_diameter_inertia = S(rng.uniform(0.5, 1.0)) * p.wheel_spin_inertia;
  return p;
}

// The closed form of docs/theory.md 3.3, only for checking the two derivations against.
template <class S>
Vec2<S> closed_form(const RobotParams<S>& p, S b, const Vec2<S>& eta, const Vec2<S>& tau) {
  const S R = p.wheel_radius, L = p.half_track, Iw = p.wheel_spin_inertia;
  const S Mv = p.total_mass() + 2 * Iw / (R * R), Mw = p.yaw_inertia() + 2 * L * L * Iw / (R * R);
  const S mcd = p.chassis_mass * p.com_offset;
  const S v = eta[0], w = eta[1];
  return Vec2<S>(((tau[0] + tau[1]) / R + mcd * w * w - 2 * b * v / (R * R)) / Mv,
                 (L * (tau[0] - tau[1]) / R - mcd * w * v - 2 * b * L * L * w / (R * R)) / Mw);
}

template <class S>
double rel_err(const Vec2<S>& a, const Vec2<S>& b) {
  return double((a - b).norm()) / (1.0 + double(b.norm()));
}

TYPED_TEST(Dynamics, LagrangeEqualsNewtonEulerOnRandomStates) {
  using S = TypeParam;
  test::Rng rng(10);
  double worst_ln = 0, worst_lr = 0, worst_closed = 0;
  for (int i = 0; i < 2000; ++i) {
    const RobotParams<S> p = random_robot<S>(rng);
    const WheelFriction<S> f{S(i % 2 ? rng.uniform(0, 0.5) : 0)};
    const S theta = S(rng.uniform(-EIGEN_PI, EIGEN_PI));
    const Vec2<S> eta(S(rng.uniform(-2, 2)), S(rng.uniform(-6, 6)));
    const Vec2<S> tau(S(rng.uniform(-10, 10)), S(rng.uniform(-10, 10)));
    const Vec2<S> a_l = lagrange::acceleration(p, f, theta, eta, tau);
    const Vec2<S> a_n = newton_euler::acceleration(p, f, eta, tau);
    const Vec2<S> a_r = ReducedDynamics<S>(p, f).acceleration(eta, tau);
    worst_ln = std::max(worst_ln, rel_err(a_l, a_n));
    worst_lr = std::max(worst_lr, rel_err(a_r, a_l));
    worst_closed = std::max(worst_closed, rel_err(a_n, closed_form(p, f.viscous, eta, tau)));
  }
  std::printf("worst relative difference: Lagrange vs Newton-Euler %.3g, reduced vs Lagrange %.3g, "
              "Newton-Euler vs the closed form %.3g\n", worst_ln, worst_lr, worst_closed);
  EXPECT_LT(worst_ln, test::roundoff<S>());
  EXPECT_LT(worst_lr, test::roundoff<S>());
  EXPECT_LT(worst_closed, test::roundoff<S>());
}

TYPED_TEST(Dynamics, ConstraintMatricesAreConsistent) {
  using S = TypeParam;
  test::Rng rng(11);
  for (int i = 0; i < 100; ++i) {
    const RobotParams<S> p = random_robot<S>(rng);
    const S theta = S(rng.uniform(-4, 4));
    const Vec2<S> eta(S(rng.uniform(-2, 2)), S(rng.uniform(-6, 6)));
    const auto m = lagrange::matrices(p, theta, eta);
    EXPECT_LT((m.A * m.S).norm(), 1e2 * test::roundoff<S>());  // S̄ spans the null space of A
    EXPECT_LT((m.M - m.M.transpose()).norm(), test::roundoff<S>());
    // Ṁ − 2V is skew-symmetric for the Christoffel form of V.
    const Vec5<S> qdot = m.S * eta;
    const auto Mdot = (lagrange::inertia_matrix_dtheta(p, theta) * qdot[2]).eval();
    const auto N = (Mdot - 2 * m.V).eval();
    EXPECT_LT((N + N.transpose()).norm(), 1e2 * test::roundoff<S>() * (1 + N.norm()));
    // ∂M/∂θ against a central difference.
    const double h = std::is_same<S, double>::value ? 1e-6 : 1e-2;
    const auto fd = ((lagrange::inertia_matrix(p, S(theta + h)) - lagrange::inertia_matrix(p, S(theta - h))) /
                     S(2 * h)).eval();
    const double fd_tol = std::is_same<S, double>::value ? 1e-7 : 1e-2;
    EXPECT_LT((fd - lagrange::inertia_matrix_dtheta(p, theta)).norm(), fd_tol);
  }
}

TYPED_TEST(Dynamics, LateralConstraintForceMatchesNewtonEuler) {
  using S = TypeParam;
  test::Rng rng(12);
  for (int i = 0; i < 200; ++i) {
    const RobotParams<S> p = random_robot<S>(rng);
    const WheelFriction<S> f{S(0.1)};
    const S theta = S(rng.uniform(-3, 3));
    const Vec2<S> eta(S(rng.uniform(-2, 2)), S(rng.uniform(-6, 6)));
    const Vec2<S> tau(S(rng.uniform(-5, 5)), S(rng.uniform(-5, 5)));
    const Vec3<S> lambda = lagrange::constraint_multipliers(p, f, theta, eta, tau);
    const auto ne = newton_euler::solve(p, f, eta, tau);
    // λ_0 is the lateral force at A (along [−sin θ, cos θ]); the wheel
    // multipliers are the traction forces (rolling rows carry −R).
    const double scale = 1 + std::abs(double(ne.lateral_force)) + ne.traction_force.norm();
    EXPECT_NEAR(lambda[0] / scale, ne.lateral_force / scale, 1e2 * test::roundoff<S>());
    EXPECT_NEAR(lambda[1] / scale, ne.traction_force[0] / scale, 1e2 * test::roundoff<S>());
    EXPECT_NEAR(lambda[2] / scale, ne.traction_force[1] / scale, 1e2 * test::roundoff<S>());
  }
}

TYPED_TEST(Dynamics, ZeroTorqueWithoutFrictionKeepsKineticEnergy) {
  using S = TypeParam;
  test::Rng rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    PlantParams<S> pp;
    pp.robot = random_robot<S>(rng);
    const Plant<S> plant(pp);
    PlantState<S> s;
    s << S(0), S(0), S(rng.uniform(-3, 3)), S(rng.uniform(-1.5, 1.5)), S(rng.uniform(-4, 4));
    const S e0 = kinetic_energy(pp.robot, Vec2<S>(s.template tail<2>()));
    for (int k = 0; k < 1000; ++k) ASSERT_EQ(plant.step(s, Vec2<S>::Zero(), S(0), S(0.01), 10), Status::ok);
    const S e1 = kinetic_energy(pp.robot, Vec2<S>(s.template tail<2>()));
    const double tol = std::is_same<S, double>::value ? 1e-9 : 1e-3;
    EXPECT_NEAR(e1 / e0, 1, tol) << trial;
  }
}

TYPED_TEST(Dynamics, FrictionDissipatesEnergy) {
  using S = TypeParam;
  PlantParams<S> pp;
  pp.friction.viscous = S(0.2);
  const Plant<S> plant(pp);
  PlantState<S> s;
  s << 0, 0, 0, S(1), S(2);
  S e = kinetic_energy(pp.robot, Vec2<S>(s.template tail<2>()));
  for (int k = 0; k < 100; ++k) {
    plant.step(s, Vec2<S>::Zero(), S(0), S(0.01), 10);
    const S e_next = kinetic_energy(pp.robot, Vec2<S>(s.template tail<2>()));
    EXPECT_LT(e_next, e);
    e = e_next;
  }
}

TEST(RobotParamsValidation, RejectsBodiesThatCannotExist) {
  RobotParams<double> p;
  EXPECT_TRUE(p.validate().ok());
  p.wheel_spin_inertia = 0.01;  // > 2 I_m
  ParamError e = p.validate();
  ASSERT_FALSE(e.ok());
  EXPECT_STREQ(e.key, "robot.wheel_spin_inertia");
  EXPECT_NE(e.message().find("2 * robot.wheel_diameter_inertia"), std::string::npos) << e.message();
  p = {};
  p.chassis_mass = -1;
  e = p.validate();
  EXPECT_EQ(e.message(), "robot.chassis_mass = -1: expected a finite value > 0");
  p = {};
  p.com_offset = std::nan("");
  EXPECT_STREQ(p.validate().key, "robot.com_offset");
  EXPECT_THROW(ReducedDynamics<double>{p}, InvalidParameter);
  // The support geometry: a centre of mass below the floor, a caster on
  // the axle and no friction are no robot.
  p = {};
  p.com_height = -p.wheel_radius;
  EXPECT_STREQ(p.validate().key, "robot.com_height");
  p = {};
  p.caster_offset = 0;
  EXPECT_STREQ(p.validate().key, "robot.caster_offset");
  p = {};
  p.friction_coefficient = 0;
  EXPECT_STREQ(p.validate().key, "robot.friction_coefficient");
  p = {};
  p.com_height = 0.3;
  p.caster_offset = -0.2;
  EXPECT_TRUE(p.validate().ok());
  WheelFriction<double> f{-0.1};
  EXPECT_STREQ(f.validate().key, "plant.friction.viscous");
}

TYPED_TEST(Dynamics, DisturbanceIsBoundedAndAdditive) {
  using S = TypeParam;
  PlantParams<S> pp;
  pp.disturbance.bias = Vec2<S>(S(0.3), S(-0.2));
  pp.disturbance.amplitude = Vec2<S>(S(0.5), S(0.5));
  pp.disturbance.frequency = S(0.5);
  for (int k = 0; k < 1000; ++k) {
    const Vec2<S> d = pp.disturbance.at(S(k * 0.013));
    EXPECT_LE(std::abs(d[0]), S(0.8) + S(1e-6));
    EXPECT_LE(std::abs(d[1]), S(0.7) + S(1e-6));
  }
  // The plant sees τ + τ_d: with τ = −τ_d the robot stays at rest.
  const Plant<S> plant(pp);
  PlantState<S> s = PlantState<S>::Zero();
  const PlantState<S> ds = plant.derivative(S(1.7), s, Vec2<S>(-pp.disturbance.at(S(1.7))));
  EXPECT_LT(ds.norm(), 1e2 * test::roundoff<S>());
}

// The plant's samples of τ_d at t + jΔ come from a rotated phasor: against
// the sines in long double they drift by about an ulp per advance, over a
// period's 20 samples and far beyond, also at f = 0.
TYPED_TEST(Dynamics, DisturbanceSequenceFollowsTheSines) {
  using S = TypeParam;
  using L = long double;
  TorqueDisturbance<S> d;
  d.bias = Vec2<S>(S(0.3), S(-0.2));
  d.amplitude = Vec2<S>(S(0.5), S(1.5));
  d.phase = Vec2<S>(S(0.4), S(-2.9));
  const S t0 = S(3.21), delta = S(0.0005);
  const int n = 2000;
  for (S f : {S(0), S(0.5), S(7)}) {
    d.frequency = f;
    typename TorqueDisturbance<S>::Sequence seq(d, t0, delta);
    L worst = 0;
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i < 2; ++i) {
        const L wt = L(2) * L(EIGEN_PI) * L(f) * (L(t0) + L(j) * L(delta));
        const L expected = L(d.bias[i]) + L(d.amplitude[i]) * std::sin(wt + L(d.phase[i]));
        worst = std::max(worst, std::fabs(L(seq.value()[i]) - expected));
      }
      seq.advance();
    }
    // |τ_d| ≤ 1.7 N m; four ulp an advance, plus the rounding of 2π f t itself.
    const L eps = L(std::numeric_limits<S>::epsilon());
    const L tol = L(1.7) * eps * (L(4 * n) + L(2 * EIGEN_PI) * L(f) * (L(t0) + L(n) * L(delta)));
    EXPECT_LT(worst, tol) << "f = " << f;
  }
  const typename TorqueDisturbance<S>::Sequence zero;
  EXPECT_EQ(zero.value(), Vec2<S>::Zero());
}

TYPED_TEST(Dynamics, PlantRejectsBadInputWithoutTouchingTheState) {
  using S = TypeParam;
  const Plant<S> plant;
  PlantState<S> s;
  s << 1, 2, 0.5, 0.3, 0.1;
  const PlantState<S> before = s;
  EXPECT_EQ(plant.step(s, Vec2<S>(S(NAN), S(0)), S(0), S(0.01), 10), Status::fault_invalid_input);
  EXPECT_EQ(plant.step(s, Vec2<S>::Zero(), S(0), S(0), 10), Status::fault_invalid_dt);
  EXPECT_EQ(plant.step(s, Vec2<S>::Zero(), S(0), S(-0.01), 10), Status::fault_invalid_dt);
  EXPECT_EQ(s, before);
}

}  // namespace
}  // namespace backstep
