// The adaptive controller's wiring (adaptive_controller.hpp), end to end:
// AdaptiveExactController stepped against a plant that tracks velocity
// perfectly (the pose moves on the arc of each command, the measured
// velocity is that command). Under that plant the tuner's step at k must be
// −η ⊙ ∂J_k/∂α, J_k = ½ e_kᵀ Γ e_k, where α acts through the command of
// step k−1: the derivative is taken here by finite differences of the whole
// chain (Kanayama's law with its limits, the arc, the error in the new
// heading's frame). That checks, without naming them, that the tuner gets
// step k−1's ∂v_c/∂α (not step k's), that G is rotated by +Δθ into the
// frame of the new heading, and that a clipped command contributes nothing.
#include "test_support.hpp"

#include <limits>

#include "backstep/adaptive_controller.hpp"

namespace backstep {
namespace adaptive_wiring_test {
namespace {

constexpr double kT = 0.01;
constexpr double kInf = std::numeric_limits<double>::infinity();

AdaptiveParams<double> wiring_params(const VelocityLimits<double>& limits) {
  AdaptiveParams<double> p;
  p.backstepping.limits = limits;
  p.tuner.adapt << true, true, true;
  p.tuner.learning_rate << 5, 200, 20;
  p.tuner.k_min.setConstant(1e-3);  // far away: no projection
  p.tuner.k_max.setConstant(1e4);
  p.tuner.min_damping = 0;          // no floor: the step is the gradient alone
  return p;
}

struct WiringResult {
  double worst_relative = 0;  ///< max over steps of ‖Δα − (−η ⊙ fd)‖ / ‖η ⊙ fd‖
  int steps = 0, clipped_rows = 0, skipped = 0;
};

/// `steps` periods from a random start against random references; at each
/// step compares the controller's gain change with −η ⊙ the finite
/// difference of J through the perfect-tracking plant.
WiringResult run_wiring(const AdaptiveParams<double>& p, unsigned seed, int steps) {
  test::Rng rng(seed);
  AdaptiveExactController<double> c(p, KinematicSensitivity<double>{}, "adaptive-exact");
  // A twin of the controller's kinematic stage, fed the same errors and
  // gains, gives the command as a function of the gains (limits included).
  KanayamaController<double> twin(p.backstepping.limits);
  PlantState<double> x;
  x << rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3), rng.uniform(0, 1), rng.uniform(-1, 1);
  c.reset(x);
  twin.reset(x.tail<2>());
  const auto random_reference = [&](const PlantState<double>& at) {
    ReferenceSample<double> r;
    r.pose << at[0] + rng.uniform(-0.5, 0.5), at[1] + rng.uniform(-0.5, 0.5), at[2] + rng.uniform(-1, 1);
    r.v = rng.uniform(0.1, 1.0);  // a different v_r each step: step k's ∂v_c/∂α is not step k−1's
    r.omega = rng.uniform(-2, 2);
    return r;
  };
  const Vec3<double> gamma = p.tuner.cost_weights, eta = p.tuner.learning_rate;
  WiringResult res;
  ReferenceSample<double> ref = random_reference(x);
  ControlOutput<double> out;
  KanayamaController<double> twin_before = twin;
  EXPECT_FALSE(is_fault(c.step(ref, x, kT, out)));
  EXPECT_EQ(out.gains, p.backstepping.gains.vector());  // no previous period: no adaptation
  KanayamaOutput<double> k_out;
  twin.step_from_error(ref, out.error, KanayamaGains<double>::from_vector(out.gains), kT, k_out);
  EXPECT_EQ(k_out.command, out.command);
  for (int k = 1; k <= steps; ++k) {
    // The period that just ended: from x under the command out.command.
    const Vec3<double> q_prev = x.head<3>(), e_prev = out.error, alpha = out.gains;
    const ReferenceSample<double> ref_prev = ref;
    x.head<3>() = integrate_arc(q_prev, out.command, kT);
    x.tail<2>() = out.command;
    ref = random_reference(x);
    // J at step k as a function of the gains of step k−1.
    const auto cost = [&](const Vec3<double>& a) {
      KanayamaController<double> kin = twin_before;
      KanayamaOutput<double> o;
      kin.step_from_error(ref_prev, e_prev, KanayamaGains<double>::from_vector(a), kT, o);
      const Vec3<double> e = tracking_error(ref.pose, integrate_arc(q_prev, o.command, kT));
      return 0.5 * e.dot(gamma.cwiseProduct(e));
    };
    Vec3<double> fd;
    for (int j = 0; j < 3; ++j) {
      const double h = 1e-5 * (1 + alpha[j]);
      Vec3<double> ap = alpha, am = alpha;
      ap[j] += h;
      am[j] -= h;
      fd[j] = (cost(ap) - cost(am)) / (2 * h);
    }
    res.clipped_rows += int(k_out.command[0] != k_out.unlimited[0]) + int(k_out.command[1] != k_out.unlimited[1]);
    EXPECT_FALSE(is_fault(c.step(ref, x, kT, out))) << k;
    const Vec3<double> expected = -eta.cwiseProduct(fd), change = out.gains - alpha;
    // A command within 1e-4 of a limit's edge has a kink inside the finite
    // difference's reach (h moves it by ~1e-5): not comparable, skipped.
    const VelocityLimits<double>& lim = p.backstepping.limits;
    const Vec2<double> last = twin_before.last_command();
    const double max_speed[2] = {lim.v_max, lim.omega_max}, max_step[2] = {lim.accel_max * kT, lim.alpha_max * kT};
    bool near_edge = false;
    for (int i = 0; i < 2; ++i) {
      const double lo = std::max(-max_speed[i], last[i] - max_step[i]), hi = std::min(max_speed[i], last[i] + max_step[i]);
      near_edge = near_edge || std::abs(k_out.unlimited[i] - lo) < 1e-4 || std::abs(k_out.unlimited[i] - hi) < 1e-4;
    }
    if (near_edge) {
      ++res.skipped;
    } else {
      res.worst_relative = std::max(res.worst_relative, (change - expected).norm() / (1e-9 + expected.norm()));
    }
    if (k_out.command[1] != k_out.unlimited[1]) {
      // ω_c was clipped: K_y and K_θ had no effect on it, and did not move.
      EXPECT_EQ(change[1], 0.0) << k;
      EXPECT_EQ(change[2], 0.0) << k;
    }
    if (k_out.command[0] != k_out.unlimited[0]) {
      EXPECT_EQ(change[0], 0.0) << k;
    }
    twin_before = twin;
    twin.step_from_error(ref, out.error, KanayamaGains<double>::from_vector(out.gains), kT, k_out);
    EXPECT_EQ(k_out.command, out.command) << k;
    ++res.steps;
  }
  return res;
}

TEST(AdaptiveWiring, GainChangeIsMinusEtaTimesTheOneStepCostGradient) {
  const VelocityLimits<double> none{kInf, kInf, kInf, kInf};
  double worst = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const WiringResult r = run_wiring(wiring_params(none), seed, 30);
    EXPECT_EQ(r.clipped_rows, 0);
    worst = std::max(worst, r.worst_relative);
  }
  std::printf("adaptive-exact gain change vs -eta * finite difference, unclipped: worst relative %.2e\n", worst);
  EXPECT_LT(worst, 1e-5);
}

// Limits that clip some commands and not others: speed limits alone, then
// rate limits alone. Through the clipped law the finite difference of a
// clipped row is zero, and so must the controller's step be.
TEST(AdaptiveWiring, AClippedCommandRowContributesNothing) {
  const VelocityLimits<double> limits[] = {{0.6, 8.0, kInf, kInf}, {kInf, kInf, 20.0, 400.0}};
  double worst = 0;
  int clipped = 0, rows = 0, skipped = 0;
  for (const VelocityLimits<double>& l : limits) {
    for (unsigned seed = 1; seed <= 20; ++seed) {
      const WiringResult r = run_wiring(wiring_params(l), 100 + seed, 30);
      worst = std::max(worst, r.worst_relative);
      clipped += r.clipped_rows;
      rows += 2 * r.steps;
      skipped += r.skipped;
    }
  }
  std::printf("adaptive-exact with limits: %d of %d command rows clipped, %d steps at a limit's edge skipped, "
              "worst relative %.2e\n",
              clipped, rows, skipped, worst);
  EXPECT_LT(skipped, rows / 100);
  EXPECT_GT(clipped, rows / 4);
  EXPECT_LT(clipped, rows * 3 / 4);
  EXPECT_LT(worst, 1e-5);
}

}  // namespace
}  // namespace adaptive_wiring_test
}  // namespace backstep
