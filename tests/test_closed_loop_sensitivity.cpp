// closed_loop_sensitivity: the plant's one-period response to the command
// through the wheel loop, against a hand derivation at rest, and its faults.
#include "test_support.hpp"

#include "backstep/closed_loop_sensitivity.hpp"

namespace backstep {
namespace {

template <class Scalar>
class ClosedLoopSensitivity : public ::testing::Test {};
TYPED_TEST_SUITE(ClosedLoopSensitivity, test::Scalars);

// At rest, without friction or disturbance, the first wheel-loop step is
// τ = K_p ∘ J_w δc (no derivative history), held over the period, so the
// robot accelerates at a = B_acc τ and moves ½ a T² ahead or turns ½ a_ω T²:
// G_cl = ½ T² [a_v; 0; a_ω] per unit command, to first order.
TYPED_TEST(ClosedLoopSensitivity, AtRestIsHalfTheAccelerationTimesTSquared) {
  using S = TypeParam;
  PlantParams<S> pp;
  pp.friction.viscous = S(0);
  const Plant<S> plant(pp);
  WheelPdParams<S> pd_params;
  pd_params.kp = Vec2<S>(S(4), S(6));  // unequal: a v command also turns the robot
  pd_params.torque_max = S(1000);
  const WheelPd<S> pd(pd_params);
  const WheelGeometry<S> geometry = pp.robot.geometry();
  const S T = S(0.01), h = std::is_same<S, double>::value ? S(1e-4) : S(1e-2);
  const PlantState<S> rest = PlantState<S>::Zero();
  const Vec2<S> still = Vec2<S>::Zero();
  Mat32<S> G;
  ASSERT_EQ(closed_loop_sensitivity(plant, pd, geometry, rest, still, S(0), T, 10, h, G),
            Status::ok);
  for (int j = 0; j < 2; ++j) {
    const Vec2<S> unit = Vec2<S>::Unit(j);
    const Vec2<S> tau = pd_params.kp.cwiseProduct(body_to_wheel(geometry, unit));
    const Vec2<S> a = plant.dynamics().input_acceleration(tau);
    const double tol = std::is_same<S, double>::value ? 1e-6 : 2e-2;
    EXPECT_NEAR(double(G(0, j)), 0.5 * double(a[0]) * double(T * T), tol * 0.5 * std::abs(double(a[0])) * double(T * T) + 1e-12) << j;
    EXPECT_NEAR(double(G(2, j)), 0.5 * double(a[1]) * double(T * T), tol * 0.5 * std::abs(double(a[1])) * double(T * T) + 1e-12) << j;
    // Lateral: the robot starts at rest, so it slides sideways only to third order.
    EXPECT_LE(std::abs(double(G(1, j))), 1e-3 * double(T * T)) << j;
  }
  // A v command on unequal wheel gains turns the robot too.
  EXPECT_NE(G(2, 0), S(0));
}

// Moving, the response lags the kinematic model's, which assumes the robot
// moves at the command from the period's start: both diagonal entries are
// positive and below the kinematic G's T.
TYPED_TEST(ClosedLoopSensitivity, MovingItIsAFractionOfTheKinematicOne) {
  using S = TypeParam;
  const Plant<S> plant{PlantParams<S>{}};
  WheelPd<S> pd{WheelPdParams<S>{}};
  PlantState<S> x;
  x << S(0), S(0), S(0.3), S(0.5), S(0.2);
  const WheelGeometry<S> geometry = PlantParams<S>{}.robot.geometry();
  WheelPdOutput<S> warm;
  pd.step(body_to_wheel(geometry, Vec2<S>(S(0.5), S(0.2))), body_to_wheel(geometry, Vec2<S>(S(0.5), S(0.2))), S(0.01), warm);
  Mat32<S> G;
  const Vec2<S> command(S(0.5), S(0.2));
  ASSERT_FALSE(is_fault(closed_loop_sensitivity(plant, pd, geometry, x, command, S(0), S(0.01), 10, S(1e-3), G)));
  EXPECT_GT(G(0, 0), S(0));
  EXPECT_LT(G(0, 0), S(0.01));
  EXPECT_GT(G(2, 1), S(0));
  EXPECT_LT(G(2, 1), S(0.01));
}

TYPED_TEST(ClosedLoopSensitivity, BadInputsFaultWithAZeroSensitivity) {
  using S = TypeParam;
  const Plant<S> plant{PlantParams<S>{}};
  const WheelPd<S> pd{WheelPdParams<S>{}};
  const WheelGeometry<S> geometry = PlantParams<S>{}.robot.geometry();
  const PlantState<S> rest = PlantState<S>::Zero();
  const Vec2<S> still = Vec2<S>::Zero();
  Mat32<S> G = Mat32<S>::Ones();
  EXPECT_EQ(closed_loop_sensitivity(plant, pd, geometry, rest, still, S(0), S(0), 10, S(1e-3), G),
            Status::fault_invalid_dt);
  EXPECT_TRUE(G.isZero(0));
  PlantState<S> bad = PlantState<S>::Zero();
  bad[3] = std::numeric_limits<S>::quiet_NaN();
  G.setOnes();
  EXPECT_EQ(closed_loop_sensitivity(plant, pd, geometry, bad, still, S(0), S(0.01), 10, S(1e-3), G),
            Status::fault_invalid_input);
  EXPECT_TRUE(G.isZero(0));
}

}  // namespace
}  // namespace backstep
