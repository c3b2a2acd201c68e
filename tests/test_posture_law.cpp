// The posture law's claims of docs/guide/motions.md ("Stopping at a pose",
// issue 33), each bound from the text: a goal band of 3 mm and 0.005 rad
// within which the command is zero until the error leaves twice the band;
// the direction (forwards or backed in) with the smaller V chosen when the
// rest begins; flipped once, and only once, when the goal lies well behind
// (|α| > 2π/3), after which the robot backs up.
#include "test_support.hpp"

#include <cmath>

#include "backstep/kanayama.hpp"

namespace backstep {
namespace {

template <class Scalar>
class PostureLaw : public ::testing::Test {};
TYPED_TEST_SUITE(PostureLaw, test::Scalars);

template <class S>
ReferenceSample<S> at_rest() {
  ReferenceSample<S> ref;
  ref.at_rest = true;
  return ref;
}

template <class S>
Vec2<double> unlimited_after(KanayamaController<S>& c, const Vec3<double>& e) {
  KanayamaOutput<S> out;
  const Status s = c.step_from_error(at_rest<S>(), e.cast<S>(), KanayamaGains<S>{}, S(0.01), out);
  EXPECT_TRUE(has(s, Status::posture));
  return out.unlimited.template cast<double>();
}

TYPED_TEST(PostureLaw, GoalBandOfThreeMillimetresAndFiveMilliradiansHeldUntilTwiceTheBand) {
  using S = TypeParam;
  const PostureGains<S> g;
  // the documented band
  EXPECT_EQ(double(g.position_tolerance), double(S(0.003)));
  EXPECT_EQ(double(g.heading_tolerance), double(S(0.005)));
  for (int axis = 0; axis < 2; ++axis) {  // 0: the position leaves the band, 1: the heading
    const auto err = [axis](double band_fraction) {
      return axis == 0 ? Vec3<double>(0.003 * band_fraction, 0, 0) : Vec3<double>(0, 0, 0.005 * band_fraction);
    };
    // Outside the band and not yet arrived: the law acts (1.5 x the band: inside the hysteresis, still acting).
    KanayamaController<S> c;
    EXPECT_GT(unlimited_after(c, err(1.5)).norm(), 0) << axis;
    EXPECT_FALSE(c.arrived());
    // Within the band (0.9 x): arrived, zero command.
    EXPECT_EQ(unlimited_after(c, err(0.9)).norm(), 0) << axis;
    EXPECT_TRUE(c.arrived());
    // Back out to 1.9 x the band: still zero, no chattering.
    EXPECT_EQ(unlimited_after(c, err(1.9)).norm(), 0) << axis;
    EXPECT_TRUE(c.arrived());
    // Beyond twice the band (2.1 x): the law acts again.
    EXPECT_GT(unlimited_after(c, err(2.1)).norm(), 0) << axis;
    EXPECT_FALSE(c.arrived());
    // and at 1.5 x it keeps acting until the band is reached again
    EXPECT_GT(unlimited_after(c, err(1.5)).norm(), 0) << axis;
  }
}

TYPED_TEST(PostureLaw, TheDirectionWithTheSmallerLyapunovFunctionIsChosenWhenTheRestBegins) {
  using S = TypeParam;
  const PostureGains<S> g;
  test::Rng rng(33);
  int backwards = 0, forwards = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3<double> e(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3));
    const double vf = double(posture_lyapunov(posture_coordinates(Vec3<S>(e.cast<S>()), S(1)), g.k_psi));
    const double vb = double(posture_lyapunov(posture_coordinates(Vec3<S>(e.cast<S>()), S(-1)), g.k_psi));
    if (std::abs(vf - vb) < 1e-3) continue;  // a tie: either is right
    KanayamaController<S> c;
    const Vec2<double> u = unlimited_after(c, e);
    const double expected = vb < vf ? -1 : 1;
    EXPECT_EQ(double(c.posture_direction()), expected) << i << " e " << e.transpose();
    (expected < 0 ? backwards : forwards)++;
    // the law drives along that direction: v_c = d k_rho rho cos(alpha), cos(alpha) >= 0 under the law
    const Vec3<S> p = posture_coordinates(Vec3<S>(e.cast<S>()), S(expected));
    if (std::cos(double(p[1])) > 0.05) {
      EXPECT_EQ(u[0] > 0, expected > 0) << i;
    }
  }
  EXPECT_GT(backwards, 500);
  EXPECT_GT(forwards, 500);
}

TYPED_TEST(PostureLaw, FlipsOnceWhenTheGoalLiesBeyondTwoThirdsOfPiBehind) {
  using S = TypeParam;
  const double third = 2 * EIGEN_PI / 3, rho = 0.01;
  const auto behind = [rho](double alpha) { return Vec3<double>(rho * std::cos(alpha), rho * std::sin(alpha), 0); };
  KanayamaController<S> c;
  unlimited_after(c, Vec3<double>(0.5, 0, 0));  // the rest begins with the goal ahead: forwards
  ASSERT_EQ(double(c.posture_direction()), 1);
  // An overshoot leaves the goal behind at |alpha| just below 2 pi / 3: no flip (the robot turns).
  for (int k = 0; k < 5; ++k) unlimited_after(c, behind(third - 0.02));
  EXPECT_EQ(double(c.posture_direction()), 1);
  for (int k = 0; k < 5; ++k) unlimited_after(c, behind(-(third - 0.02)));
  EXPECT_EQ(double(c.posture_direction()), 1);
  // Just beyond: flipped, and the robot backs up towards the goal (v_c < 0).
  const Vec2<double> u = unlimited_after(c, behind(third + 0.02));
  EXPECT_EQ(double(c.posture_direction()), -1);
  EXPECT_LT(u[0], 0);
  // The flipped direction sees the goal at |alpha| = pi/3 - 0.02: the same error, again and again, never
  // flips back; nor do errors anywhere within +-2 pi / 3 of its own axis.
  for (int k = 0; k < 50; ++k) unlimited_after(c, behind(third + 0.02));
  EXPECT_EQ(double(c.posture_direction()), -1);
  for (double a = EIGEN_PI - (third - 0.02); a <= EIGEN_PI + (third - 0.02); a += 0.05) {
    unlimited_after(c, behind(a));
    EXPECT_EQ(double(c.posture_direction()), -1) << a;
  }
}

}  // namespace
}  // namespace backstep
