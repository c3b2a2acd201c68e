// FixedWaypointTrajectory (issue 16): the firmware's waypoint path, fixed
// capacity, no heap. It must sample exactly as WaypointTrajectory, report
// bad input with the same keys without throwing, and never allocate.
#include "test_support.hpp"

#include <array>
#include <cstring>
#include <string>
#include <vector>

#include "backstep/trajectory.hpp"

namespace backstep {
namespace {

template <class Scalar>
class FixedWaypoints : public ::testing::Test {};
TYPED_TEST_SUITE(FixedWaypoints, test::Scalars);

using Interp = WaypointInterpolation;

template <class S>
bool same_bits(S a, S b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Every field of two samples, bit for bit (a -0 against +0 counts as different).
template <class S>
::testing::AssertionResult identical(const ReferenceSample<S>& a, const ReferenceSample<S>& b) {
  const S fa[] = {a.pose[0], a.pose[1], a.pose[2], a.v, a.omega, a.v_dot, a.omega_dot};
  const S fb[] = {b.pose[0], b.pose[1], b.pose[2], b.v, b.omega, b.v_dot, b.omega_dot};
  const char* names[] = {"x", "y", "theta", "v", "omega", "v_dot", "omega_dot"};
  for (int i = 0; i < 7; ++i)
    if (!same_bits(fa[i], fb[i]))
      return ::testing::AssertionFailure() << names[i] << ": " << double(fa[i]) << " vs " << double(fb[i]);
  if (a.at_rest != b.at_rest) return ::testing::AssertionFailure() << "at_rest differs";
  return ::testing::AssertionSuccess();
}

// A curvy forward path, and one with a hold (waypoints 1 and 2 at the same
// place) and two cusps (at waypoints 2 and 4, where travel turns by > 90°).
template <class S>
std::vector<Waypoint<S>> curvy() {
  return {{S(0), S(0), S(0)}, {S(2), S(1), S(0.5)}, {S(4), S(2), S(0)}, {S(7), S(2), S(-1)}, {S(9), S(0), S(-1)}};
}
template <class S>
std::vector<Waypoint<S>> cusps_and_hold() {
  return {{S(0), S(0), S(0)},       {S(2), S(1), S(0)},       {S(3), S(1), S(0)},     {S(5), S(0.3), S(0.2)},
          {S(7), S(0.3), S(1.5)},   {S(9), S(0.3), S(0.5)},   {S(10.5), S(1), S(0.4)}};
}

template <class S, std::size_t N>
void expect_identical_samples(const std::vector<Waypoint<S>>& pts, Interp interp, Motion motion, const char* what) {
  const WaypointTrajectory<S> reference(pts, interp, motion);
  const FixedWaypointTrajectory<S, N> fixed(pts.data(), pts.size(), interp, motion);
  EXPECT_EQ(fixed.waypoints().size(), pts.size());
  EXPECT_TRUE(same_bits(fixed.start_time(), reference.start_time()));
  EXPECT_TRUE(same_bits(fixed.end_time(), reference.end_time()));
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) EXPECT_EQ(fixed.reversed(i), reference.reversed(i)) << what << i;
  int checked = 0;
  const S t0 = pts.front().t - S(1), t1 = pts.back().t + S(1);
  for (int k = 0; k <= 4000; ++k) {  // dense, off the knots
    const S t = t0 + (t1 - t0) * S(k) / S(4000);
    EXPECT_TRUE(identical(fixed.sample(t), reference.sample(t))) << what << " t = " << double(t);
    ++checked;
  }
  for (const Waypoint<S>& p : pts) {  // on the knots and just either side
    for (const S t : {p.t, std::nextafter(p.t, t0), std::nextafter(p.t, t1)}) {
      EXPECT_TRUE(identical(fixed.sample(t), reference.sample(t))) << what << " t = " << double(t);
      ++checked;
    }
  }
  EXPECT_GT(checked, 4000);
}

TYPED_TEST(FixedWaypoints, SamplesBitIdenticalToWaypointTrajectory) {
  using S = TypeParam;
  for (const Interp interp : {Interp::linear, Interp::cubic}) {
    for (const Motion m : {Motion::forward, Motion::reverse, Motion::autodetect}) {
      expect_identical_samples<S, 5>(curvy<S>(), interp, m, "curvy");  // exactly at capacity
      expect_identical_samples<S, 16>(cusps_and_hold<S>(), interp, m, "cusps and hold");
    }
  }
}

// The auto path really has what the comparison claims to cover: backwards
// segments after each cusp, a hold at rest, and a cusp where a cubic stops.
TYPED_TEST(FixedWaypoints, TheAutoPathHasCuspsAndAHold) {
  using S = TypeParam;
  const auto pts = cusps_and_hold<S>();
  const FixedWaypointTrajectory<S, 8> fixed(pts.data(), pts.size(), Interp::cubic, Motion::autodetect);
  const bool expected_reverse[] = {false, false, true, true, false, false};
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(fixed.reversed(i), expected_reverse[i]) << i;
  EXPECT_TRUE(fixed.sample(S(2.5)).at_rest);  // the hold
  EXPECT_EQ(fixed.sample(S(2.5)).v, S(0));
  EXPECT_LT(fixed.sample(S(4)).v, S(0));  // backing up after the first cusp
  EXPECT_GT(fixed.sample(S(8)).v, S(0));  // forwards again after the second
  EXPECT_LT(std::abs(double(fixed.sample(S(7) - S(1e-3)).v)), 0.01);  // coming to rest at the cusp
  EXPECT_TRUE(fixed.sample(S(11)).at_rest);
}

// A braced list, a copy and the Trajectory interface give the same samples.
TYPED_TEST(FixedWaypoints, ListConstructionCopyAndInterface) {
  using S = TypeParam;
  using F = FixedWaypointTrajectory<S, 4>;
  const F fixed({{S(0), S(0), S(0)}, {S(1), S(1), S(0)}, {S(3), S(1), S(1)}}, F::Interpolation::cubic);
  const F copy = fixed;
  const Trajectory<S>& as_trajectory = copy;
  const WaypointTrajectory<S> reference({{S(0), S(0), S(0)}, {S(1), S(1), S(0)}, {S(3), S(1), S(1)}},
                                        WaypointTrajectory<S>::Interpolation::cubic);
  static_assert(noexcept(fixed.sample(S(0))), "sampling is noexcept");
  static_assert(F::capacity() == 4, "capacity is the template parameter");
  EXPECT_EQ(fixed.interpolation(), Interp::cubic);
  EXPECT_EQ(fixed.motion(), Motion::forward);
  for (int k = 0; k < 50; ++k) {
    const S t = S(0.07) * S(k);
    EXPECT_TRUE(identical(as_trajectory.sample(t), reference.sample(t))) << t;
  }
}

// The message WaypointTrajectory throws for these points.
template <class S>
std::string vector_message(const std::vector<Waypoint<S>>& pts) {
  try {
    WaypointTrajectory<S>(pts, Interp::cubic);
  } catch (const InvalidParameter& e) {
    return e.what();
  }
  return "(valid)";
}

TYPED_TEST(FixedWaypoints, ReportsBadWaypointsWithoutThrowing) {
  using S = TypeParam;
  using F = FixedWaypointTrajectory<S, 4>;
  // Too few: the key, the count and the message of WaypointTrajectory.
  const std::vector<Waypoint<S>> one = {{S(0), S(0), S(0)}};
  const ParamError few = F::validate(one.data(), one.size());
  ASSERT_FALSE(few.ok());
  EXPECT_STREQ(few.key, "trajectory.waypoints");
  EXPECT_EQ(few.value, 1.0);
  EXPECT_EQ(few.message(), vector_message(one));
  EXPECT_EQ(F::validate(nullptr, 0).message(), F::validate(one.data(), 0).message());
  EXPECT_STREQ(F::validate(nullptr, 0).key, "trajectory.waypoints");
  // Over the capacity: the same key, the count and the capacity.
  const std::vector<Waypoint<S>> five = {
      {S(0), S(0), S(0)}, {S(1), S(1), S(0)}, {S(2), S(2), S(0)}, {S(3), S(3), S(0)}, {S(4), S(4), S(0)}};
  const ParamError over = F::validate(five.data(), five.size());
  ASSERT_FALSE(over.ok());
  EXPECT_STREQ(over.key, "trajectory.waypoints");
  EXPECT_EQ(over.message(), "trajectory.waypoints = 5: expected at most 4 waypoints");
  EXPECT_TRUE(F::validate(five.data(), 4).ok());  // the first four fit
  EXPECT_TRUE((FixedWaypointTrajectory<S, 5>::validate(five.data(), five.size()).ok()));
  EXPECT_STREQ((FixedWaypointTrajectory<S, 1000>::validate(five.data(), 1001).expected), "at most 1000 waypoints");
  EXPECT_STREQ(F::validate(nullptr, 3).key, "trajectory.waypoints");
  // Times not increasing, a NaN: WaypointTrajectory's keys and messages.
  const std::vector<Waypoint<S>> repeated = {{S(0), S(0), S(0)}, {S(1), S(1), S(1)}, {S(1), S(2), S(2)}};
  const std::vector<Waypoint<S>> nan = {{S(0), S(0), S(0)}, {S(1), std::numeric_limits<S>::quiet_NaN(), S(1)}};
  for (const auto& bad : {repeated, nan}) {
    const ParamError e = F::validate(bad.data(), bad.size());
    ASSERT_FALSE(e.ok());
    EXPECT_EQ(e.message(), vector_message(bad));
  }
  EXPECT_STREQ(F::validate(repeated.data(), repeated.size()).key, "trajectory.waypoints[].t");
  EXPECT_STREQ(F::validate(nan.data(), nan.size()).key, "trajectory.waypoints[].x");
  // With exceptions the constructor throws what validate() reports.
  try {
    F(five.data(), five.size(), Interp::linear);
    FAIL() << "no exception";
  } catch (const InvalidParameter& e) {
    EXPECT_EQ(e.key(), "trajectory.waypoints");
    EXPECT_EQ(std::string(e.what()), over.message());
  }
  EXPECT_THROW(F(one.data(), one.size(), Interp::linear), InvalidParameter);
}

TYPED_TEST(FixedWaypoints, ConstructingAndSamplingAllocateNothing) {
  using S = TypeParam;
  const std::vector<Waypoint<S>> pts = cusps_and_hold<S>();
  const long before = test::allocation_count();
  const WaypointTrajectory<S> vector_backed(pts, Interp::cubic, Motion::autodetect);
  EXPECT_GT(test::allocation_count() - before, 0);  // the counter sees std::vector's storage
  test::NoAllocationScope guard;
  for (const Interp interp : {Interp::linear, Interp::cubic}) {
    for (const Motion m : {Motion::forward, Motion::reverse, Motion::autodetect}) {
      EXPECT_TRUE((FixedWaypointTrajectory<S, 8>::validate(pts.data(), pts.size()).ok()));
      const FixedWaypointTrajectory<S, 8> fixed(pts.data(), pts.size(), interp, m);
      const FixedWaypointTrajectory<S, 8> listed({{S(0), S(0), S(0)}, {S(1), S(1), S(0)}}, interp, m);
      S sum = S(0);
      for (int k = 0; k < 200; ++k) sum += fixed.sample(S(0.06) * S(k)).v + listed.sample(S(0.01) * S(k)).v;
      EXPECT_TRUE(std::isfinite(double(sum)));
    }
  }
  EXPECT_EQ(guard.allocations(), 0);
}

}  // namespace
}  // namespace backstep
