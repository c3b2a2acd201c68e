#include "test_support.hpp"

#include "backstep/kanayama.hpp"
#include "backstep/rk4.hpp"
#include "support/lyapunov_testing.hpp"

namespace backstep {
namespace {

template <class Scalar>
class Kanayama : public ::testing::Test {};
TYPED_TEST_SUITE(Kanayama, test::Scalars);

// Under perfect velocity tracking (the robot moves exactly at [v_c, ω_c]),
// V = ½(e_x²+e_y²) + (1 − cos e_θ)/K_y has V̇ = −K_x e_x² − v_r K_θ sin² e_θ / K_y.
TYPED_TEST(Kanayama, LyapunovFunctionDecreasesUnderPerfectVelocityTracking) {
  using S = TypeParam;
  test::Rng rng(20);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const KanayamaGains<S> k{S(rng.uniform(0.1, 10)), S(rng.uniform(1, 100)), S(rng.uniform(0.5, 30))};
    const S vr = S(rng.uniform(0.05, 2)), wr = S(rng.uniform(-2, 2));
    const Vec3<S> q(S(rng.uniform(-2, 2)), S(rng.uniform(-2, 2)), S(rng.uniform(-3, 3)));
    const Vec3<S> qr(q[0] + S(rng.uniform(-1, 1)), q[1] + S(rng.uniform(-1, 1)), S(rng.uniform(-3, 3)));
    // The law is evaluated in Scalar; the motion is integrated in double.
    const Vec3<S> e = tracking_error(qr, q);
    const Vec2<double> vc = kanayama_law(e, vr, wr, k).template cast<double>();
    const auto m = test::kanayama_lyapunov_along_motion(q.template cast<double>(), qr.template cast<double>(), vc,
                                                        double(vr), double(wr), double(k.k_y));
    const double Vdot = -double(k.k_x * e[0] * e[0]) - double(vr * k.k_theta * std::sin(e[2]) * std::sin(e[2]) / k.k_y);
    const double tol = std::is_same<S, double>::value ? 1e-6 : 1e-3;
    // The measured rate (of the motion the law commands) is the formula's,
    // and so is never positive; the formula alone is ≤ 0 by construction.
    EXPECT_NEAR(m.rate, Vdot, tol * (1 + std::abs(Vdot))) << i;
    EXPECT_LE(m.rate, tol * (1 + std::abs(Vdot))) << i;
    if (Vdot < -1e-3) {
      EXPECT_LT(m.value_at_h, m.value);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1500);
}

// Along a closed loop of the kinematic model with perfect tracking, V never
// rises and the error converges.
TYPED_TEST(Kanayama, KinematicClosedLoopConverges) {
  using S = TypeParam;
  const KanayamaGains<S> k{S(1), S(55), S(15)};
  const S vr = S(0.5), wr = S(0.2);
  Vec3<S> q(S(0), S(1), S(0.5)), qr(S(0), S(0), S(0));
  double V_prev = 1e9;
  const S dt = S(0.001);
  for (int n = 0; n < 20000; ++n) {
    const Vec3<S> e = tracking_error(qr, q);
    const double V = kanayama_lyapunov(e, k.k_y);
    EXPECT_LE(V, V_prev + 1e-6) << n;
    V_prev = V;
    const Vec2<S> vc = kanayama_law(e, vr, wr, k);
    q = integrate_arc(q, vc, dt);
    qr = integrate_arc(qr, Vec2<S>(vr, wr), dt);
  }
  EXPECT_LT(tracking_error(qr, q).norm(), 1e-3);
}

TYPED_TEST(Kanayama, LimitsClipSpeedAndAcceleration) {
  using S = TypeParam;
  VelocityLimits<S> lim;
  lim.v_max = S(1);
  lim.omega_max = S(2);
  lim.accel_max = S(1);
  lim.alpha_max = S(10);
  KanayamaController<S> c(lim);
  ReferenceSample<S> ref;
  ref.pose << S(10), S(10), S(0);  // far away: huge unlimited command
  ref.v = S(1);
  KanayamaOutput<S> out;
  const S dt = S(0.01);
  Status st = c.step(ref, Vec3<S>::Zero(), KanayamaGains<S>{}, dt, out);
  EXPECT_TRUE(has(st, Status::command_limited));
  EXPECT_NEAR(out.command[0], S(0.01), 1e-6);  // accel_max · dt from rest
  EXPECT_NEAR(out.command[1], S(0.1), 1e-6);   // alpha_max · dt
  for (int i = 0; i < 1000; ++i) c.step(ref, Vec3<S>::Zero(), KanayamaGains<S>{}, dt, out);
  EXPECT_NEAR(out.command[0], S(1), 1e-5);
  EXPECT_NEAR(out.command[1], S(2), 1e-5);
  EXPECT_GT(out.unlimited[1], S(2));
}

// set_acceleration_range (the traction and tipping limits' v̇_c range):
// from the next step on, v̇_c stays within [lo, hi] as well as within
// ±accel_max, every period, speeding up and braking; ω_c is not touched.
TYPED_TEST(Kanayama, AccelerationRangeBoundsTheCommandRateEveryPeriod) {
  using S = TypeParam;
  VelocityLimits<S> lim;  // accel_max 5 m/s², v_max 1.5 m/s
  KanayamaController<S> c(lim);
  const S lo = S(-1.5), hi = S(0.8), dt = S(0.01);
  c.set_acceleration_range(lo, hi);
  ReferenceSample<S> ref;
  ref.v = S(1);
  KanayamaOutput<S> out;
  const double tol = 1e-6 * double(lim.v_max) / double(dt);  // the rate of a round-off in v_c
  for (const S target : {S(20), S(-20)}) {  // far ahead: full speed; far behind: brake and reverse
    ref.pose << target, S(0), S(0);
    bool at_hi = false, at_lo = false;
    for (int k = 0; k < 400; ++k) {
      const S before = c.last_command()[0];
      const Status st = c.step(ref, Vec3<S>::Zero(), KanayamaGains<S>{}, dt, out);
      const double rate = double(out.command[0] - before) / double(dt);
      EXPECT_NEAR(rate, double(out.command_rate[0]), tol) << k;
      EXPECT_LE(rate, double(hi) + tol) << k;
      EXPECT_GE(rate, double(lo) - tol) << k;
      const bool at_range = std::abs(rate - double(hi)) < tol || std::abs(rate - double(lo)) < tol;
      if (at_range) { EXPECT_TRUE(has(st, Status::traction_limited)) << k; }
      at_hi = at_hi || std::abs(rate - double(hi)) < tol;
      at_lo = at_lo || std::abs(rate - double(lo)) < tol;
    }
    EXPECT_TRUE(target > 0 ? at_hi : at_lo);  // the range, not accel_max, limited
    EXPECT_NEAR(double(out.command[0]), target > 0 ? double(lim.v_max) : -double(lim.v_max), 1e-4);
  }
  // ω_c's own limit (alpha_max) is all that bounds the turn rate's change.
  ref.pose << S(0), S(5), S(0);
  c.step(ref, Vec3<S>::Zero(), KanayamaGains<S>{}, dt, out);
  EXPECT_GT(std::abs(double(out.command_rate[1])), 0.5 * double(lim.alpha_max));
}

TYPED_TEST(Kanayama, FaultsKeepTheLastCommand) {
  using S = TypeParam;
  KanayamaController<S> c;
  ReferenceSample<S> ref;
  ref.v = S(0.5);
  ref.pose << S(0.1), S(0.1), S(0);
  KanayamaOutput<S> out;
  c.step(ref, Vec3<S>::Zero(), KanayamaGains<S>{}, S(0.01), out);
  const Vec2<S> last = c.last_command();
  ReferenceSample<S> bad = ref;
  bad.pose[0] = S(NAN);
  EXPECT_EQ(c.step(bad, Vec3<S>::Zero(), KanayamaGains<S>{}, S(0.01), out), Status::fault_invalid_input);
  EXPECT_EQ(c.step(ref, Vec3<S>(S(INFINITY), S(0), S(0)), KanayamaGains<S>{}, S(0.01), out),
            Status::fault_invalid_input);
  EXPECT_EQ(c.step(ref, Vec3<S>::Zero(), KanayamaGains<S>{S(1), S(-1), S(1)}, S(0.01), out),
            Status::fault_invalid_input);
  EXPECT_EQ(c.step(ref, Vec3<S>::Zero(), KanayamaGains<S>{}, S(0), out), Status::fault_invalid_dt);
  EXPECT_EQ(c.last_command(), last);
  EXPECT_TRUE(all_finite(out.command));
}

TEST(KanayamaValidation, NamesTheKey) {
  KanayamaGains<double> g{1, 0, 15};
  EXPECT_EQ(g.validate().message(), "controller.gains.k_y = 0: expected a finite value > 0");
  VelocityLimits<double> l;
  l.omega_max = -1;
  EXPECT_STREQ(l.validate().key, "controller.limits.omega_max");
  l.omega_max = INFINITY;
  EXPECT_TRUE(l.validate().ok());
  EXPECT_THROW(KanayamaController<double>(VelocityLimits<double>{0, 1, 1, 1}), InvalidParameter);
}

}  // namespace
}  // namespace backstep
