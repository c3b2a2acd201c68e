#include "test_support.hpp"

#include "backstep/nmpc.hpp"

namespace backstep {
namespace {

template <class Scalar>
class NmpcRtiTest : public ::testing::Test {};
TYPED_TEST_SUITE(NmpcRtiTest, test::Scalars);

constexpr int kN = 20;

template <class S>
NmpcParams<S> params() {
  NmpcParams<S> p;  // nmpc_settings.hpp's defaults: N = 20, h = 50 ms, the weights
  p.limits.v_max = S(1);
  p.limits.omega_max = S(2);
  p.limits.accel_max = S(2);
  p.limits.alpha_max = S(10);
  return p;
}

// A reference the model can follow exactly: the RK4 rollout of `inputs` from q_start.
template <class S>
NmpcReference<S, kN> rollout(const Vec3<S>& q_start, const Eigen::Matrix<S, 2, kN>& inputs, S h) {
  NmpcReference<S, kN> ref;
  ref.inputs = inputs;
  Vec3<S> q = q_start, next;
  for (int k = 0; k < kN; ++k) {
    unicycle_rk4_step(q, Vec2<S>(inputs.col(k)), h, next);
    q = next;
    ref.poses.col(k) = q;
  }
  return ref;
}

// Inputs inside the bounds and the rate bounds of params(): a speed ramp and a turn that reverses.
template <class S>
Eigen::Matrix<S, 2, kN> feasible_inputs() {
  Eigen::Matrix<S, 2, kN> u;
  for (int k = 0; k < kN; ++k) u.col(k) << S(0.5) + S(0.01) * S(k), S(0.8) * std::sin(S(0.2) * S(k));
  return u;
}

template <class S>
Eigen::Matrix<S, 2, kN> random_inputs(test::Rng& rng) {
  Eigen::Matrix<S, 2, kN> u;
  for (int k = 0; k < kN; ++k) u.col(k) << S(rng.uniform(-1, 1)), S(rng.uniform(-2, 2));
  return u;
}

// The bounds and the rate bounds of the problem, from u_prev, with slack tol.
template <class S>
void expect_feasible(const NmpcParams<S>& p, const Eigen::Matrix<S, 2, kN>& u, const Vec2<S>& u_prev, double tol,
                     const std::string& what) {
  Vec2<S> last = u_prev;
  for (int k = 0; k < kN; ++k) {
    EXPECT_LE(std::abs(double(u(0, k))), double(p.limits.v_max) + tol) << what << " k = " << k;
    EXPECT_LE(std::abs(double(u(1, k))), double(p.limits.omega_max) + tol) << what << " k = " << k;
    EXPECT_LE(std::abs(double(u(0, k) - last[0])), double(p.limits.accel_max * p.step) + tol) << what << " k = " << k;
    EXPECT_LE(std::abs(double(u(1, k) - last[1])), double(p.limits.alpha_max * p.step) + tol) << what << " k = " << k;
    last = u.col(k);
  }
}

// linearize(): the cost is cost()'s, the gradient is the exact gradient of cost() (central
// differences) and the Hessian is symmetric positive definite; at a point where the state
// residuals vanish the Gauss–Newton Hessian is the exact one (differences of the gradient).
TYPED_TEST(NmpcRtiTest, GradientIsExactAndHessianIsGaussNewton) {
  using S = TypeParam;
  const bool is_double = std::is_same<S, double>::value;
  const NmpcParams<S> p = params<S>();
  NmpcRti<S, kN> nmpc(p);
  test::Rng rng(31);
  for (int trial = 0; trial < 5; ++trial) {
    const Vec3<S> q0(S(rng.uniform(-1, 1)), S(rng.uniform(-1, 1)), S(rng.uniform(-3, 3)));
    const NmpcReference<S, kN> ref = rollout<S>(Vec3<S>::Zero(), random_inputs<S>(rng), p.step);
    const Vec2<S> u_prev(S(rng.uniform(-1, 1)), S(rng.uniform(-2, 2)));
    const Eigen::Matrix<S, 2, kN> u = random_inputs<S>(rng);
    nmpc.set_inputs(u);
    const S j = nmpc.linearize(q0, ref, u_prev);
    EXPECT_NEAR(double(j), double(nmpc.cost(q0, ref, u_prev, u)), 1e-5 * (1 + double(j)));
    const S delta = is_double ? S(1e-6) : S(1e-2);
    for (int i = 0; i < 2 * kN; ++i) {
      Eigen::Matrix<S, 2, kN> up = u, um = u;
      up(i % 2, i / 2) += delta;
      um(i % 2, i / 2) -= delta;
      const double fd = (double(nmpc.cost(q0, ref, u_prev, up)) - double(nmpc.cost(q0, ref, u_prev, um))) /
                        (2 * double(delta));
      EXPECT_NEAR(double(nmpc.gradient()[i]), fd, (is_double ? 1e-6 : 2e-2) * (1 + std::abs(fd)))
          << "trial " << trial << " variable " << i;
    }
    EXPECT_TRUE(nmpc.hessian().isApprox(nmpc.hessian().transpose(), S(1e-6)));
    EXPECT_GT(nmpc.hessian().template cast<double>().llt().matrixL().toDenseMatrix().diagonal().minCoeff(), 0.0);
  }
  // Zero state residuals: the reference is the rollout of u itself from q0.
  const Eigen::Matrix<S, 2, kN> u = feasible_inputs<S>();
  const Vec3<S> q0(S(0.1), S(-0.2), S(0.3));
  const NmpcReference<S, kN> ref = rollout<S>(q0, u, p.step);
  const Vec2<S> u_prev(S(0.4), S(0));
  nmpc.set_inputs(u);
  nmpc.linearize(q0, ref, u_prev);
  const typename NmpcRti<S, kN>::Hessian h = nmpc.hessian();
  const S delta = is_double ? S(1e-5) : S(3e-2);
  for (int i = 0; i < 2 * kN; ++i) {
    Eigen::Matrix<S, 2, kN> up = u, um = u;
    up(i % 2, i / 2) += delta;
    um(i % 2, i / 2) -= delta;
    nmpc.set_inputs(up);
    nmpc.linearize(q0, ref, u_prev);
    const Eigen::Matrix<double, 2 * kN, 1> gp = nmpc.gradient().template cast<double>();
    nmpc.set_inputs(um);
    nmpc.linearize(q0, ref, u_prev);
    const Eigen::Matrix<double, 2 * kN, 1> fd = (gp - nmpc.gradient().template cast<double>()) / (2 * double(delta));
    EXPECT_LE((h.col(i).template cast<double>() - fd).template lpNorm<Eigen::Infinity>(),
              (is_double ? 1e-6 : 2e-2) * (1 + fd.template lpNorm<Eigen::Infinity>()))
        << "column " << i;
  }
}

// A known optimum: for a reference the model follows exactly with constant inputs (an arc), from
// its start pose and with the last command those inputs, the optimum is the reference's inputs at
// zero cost (every term vanishes, the rates' too). Started from a warm start that is another
// problem's solution, the SQP iterations reach it.
TYPED_TEST(NmpcRtiTest, ReachesAKnownOptimum) {
  using S = TypeParam;
  const bool is_double = std::is_same<S, double>::value;
  NmpcParams<S> p = params<S>();
  p.sqp_iterations = 30;
  NmpcRti<S, kN> nmpc(p);
  Eigen::Matrix<S, 2, kN> u_star;
  u_star.row(0).setConstant(S(0.6));
  u_star.row(1).setConstant(S(-0.8));
  const Vec3<S> q0(S(0.1), S(-0.2), S(0.3));
  const NmpcReference<S, kN> ref = rollout<S>(q0, u_star, p.step);
  // Another problem first: 0.3 m off the reference, heading 0.5 rad off, at rest.
  NmpcSolveInfo<S> info = nmpc.solve(Vec3<S>(S(0.1), S(0.1), S(0.8)), ref, Vec2<S>::Zero());
  ASSERT_TRUE(info.usable());
  ASSERT_GT((nmpc.inputs() - u_star).template lpNorm<Eigen::Infinity>(), S(0.1));
  info = nmpc.solve(q0, ref, Vec2<S>(u_star.col(0)));
  ASSERT_EQ(info.status, NmpcSolveStatus::converged) << info.sqp_iterations;
  EXPECT_GT(info.sqp_iterations, 1);
  EXPECT_LE((nmpc.inputs() - u_star).template lpNorm<Eigen::Infinity>(), S(is_double ? 1e-6 : 2e-3));
  EXPECT_LE(double(nmpc.cost(q0, ref, Vec2<S>(u_star.col(0)), nmpc.inputs())), is_double ? 1e-10 : 1e-5);
  EXPECT_LE((nmpc.states() - ref.poses).template lpNorm<Eigen::Infinity>(), S(is_double ? 1e-6 : 2e-3));
}

// With bounds active the converged plan is a KKT point of the NLP: the exact gradient of the cost
// at the plan is Cᵀ z for the last QP's multipliers (z ≥ 0, zero on rows the plan does not touch),
// with the rows C as the problem states them: the box, the rates from u_−1 and between stages.
TYPED_TEST(NmpcRtiTest, ConvergedPlanIsAKktPointWithActiveBounds) {
  using S = TypeParam;
  const bool is_double = std::is_same<S, double>::value;
  NmpcParams<S> p = params<S>();
  p.sqp_iterations = 50;
  NmpcRti<S, kN> nmpc(p);
  // The reference runs at 1.2 m/s on a tight turn, faster than v_max and turning at ω_max and more;
  // the robot starts at rest, 0.3 m behind: speed, turn-rate and rate bounds are all active.
  Eigen::Matrix<S, 2, kN> u_ref;
  for (int k = 0; k < kN; ++k) u_ref.col(k) << S(1.2), S(2.5);
  const NmpcReference<S, kN> ref = rollout<S>(Vec3<S>::Zero(), u_ref, p.step);
  const Vec3<S> q0(S(-0.3), S(0), S(0));
  const Vec2<S> u_prev(S(0), S(0));
  const NmpcSolveInfo<S> info = nmpc.solve(q0, ref, u_prev);
  ASSERT_EQ(info.status, NmpcSolveStatus::converged) << info.sqp_iterations;
  const Eigen::Matrix<S, 2, kN> u = nmpc.inputs();
  expect_feasible(p, u, u_prev, is_double ? 1e-12 : 1e-6, "plan");
  const auto& z = nmpc.qp_solver().multipliers();  // rows: ΔU ≥ l, −ΔU ≥ −u, DΔU ≥ d, −DΔU ≥ −e (lag 2)
  nmpc.set_inputs(u);
  nmpc.linearize(q0, ref, u_prev);
  Eigen::Matrix<double, 2 * kN, 1> ctz = (z.col(0) - z.col(1)).matrix().template cast<double>();
  for (int j = 2; j < 2 * kN; ++j) {
    ctz[j] += double(z(j, 2) - z(j, 3));
    ctz[j - 2] -= double(z(j, 2) - z(j, 3));
  }
  const Eigen::Matrix<double, 2 * kN, 1> g = nmpc.gradient().template cast<double>();
  EXPECT_LE((g - ctz).template lpNorm<Eigen::Infinity>(), (is_double ? 1e-5 : 5e-2) * (1 + g.template lpNorm<Eigen::Infinity>()))
      << "gradient " << g.transpose() << "\nCᵀz " << ctz.transpose();
  EXPECT_GE(double(z.minCoeff()), 0.0);
  // The speed bound and the first rate bound (from rest) are active, and the multipliers of rows
  // the plan is far from vanish.
  const S r = p.limits.accel_max * p.step;
  int active = 0;
  for (int k = 0; k < kN; ++k)
    for (int c = 0; c < 2; ++c) {
      const int j = 2 * k + c;
      const S box = c == 0 ? p.limits.v_max : p.limits.omega_max;
      const S rate = c == 0 ? r : p.limits.alpha_max * p.step;
      // The QP folds the first rate bound into u_0's box rows, and has no difference rows at k = 0.
      const S lo = k == 0 ? std::max(-box, u_prev[c] - rate) : -box;
      const S hi = k == 0 ? std::min(box, u_prev[c] + rate) : box;
      const S d = k == 0 ? S(0) : u(c, k) - u(c, k - 1);
      const S big = S(1e9);
      const S slack[4] = {u(c, k) - lo, hi - u(c, k), k == 0 ? big : d + rate, k == 0 ? big : rate - d};
      for (int kind = 0; kind < 4; ++kind) {
        if (slack[kind] > S(0.05)) {
          EXPECT_LE(double(z(j, kind)), is_double ? 1e-4 : 5e-2) << j << " " << kind;
        }
        active += slack[kind] < S(1e-3) ? 1 : 0;
      }
    }
  EXPECT_GE(active, 3);
  EXPECT_NEAR(double(u(0, 0)), double(r), 1e-6);  // from rest, the first speed is the rate bound
}

// Warm start by shifting: with one SQP step a solve linearises at its starting point, so the cost
// it reports is the cost of the start. After a solve, the next solve starts from that plan shifted
// by one step with u_N−1 repeated; after reset(), from the reference inputs clipped to the box.
TYPED_TEST(NmpcRtiTest, WarmStartIsThePlanShiftedByOneStep) {
  using S = TypeParam;
  NmpcParams<S> p = params<S>();
  p.sqp_iterations = 1;
  NmpcRti<S, kN> nmpc(p);
  const CircularTrajectory<S> circle(Vec2<S>::Zero(), S(1.5), S(0.5));
  const auto reference_at = [&](S t) {
    NmpcReference<S, kN> ref;
    for (int k = 0; k < kN; ++k) {
      const ReferenceSample<S> in = circle.sample(t + S(k) * p.step);
      ref.inputs.col(k) << in.v, in.omega;
      ref.poses.col(k) = circle.sample(t + S(k + 1) * p.step).pose;
    }
    return ref;
  };
  const S tol = S(std::is_same<S, double>::value ? 1e-10 : 1e-4);
  Vec3<S> q0 = circle.sample(S(0)).pose + Vec3<S>(S(0.2), S(-0.1), S(0.3));
  Vec2<S> u_prev = Vec2<S>::Zero();
  NmpcReference<S, kN> ref = reference_at(S(0));
  // Cold: the reference inputs (inside the box here).
  NmpcSolveInfo<S> info = nmpc.solve(q0, ref, u_prev);
  ASSERT_TRUE(info.usable());
  EXPECT_NEAR(double(info.cost), double(nmpc.cost(q0, ref, u_prev, ref.inputs)), double(tol) * (1 + double(info.cost)));
  for (int solve = 1; solve < 6; ++solve) {
    const Eigen::Matrix<S, 2, kN> plan = nmpc.inputs();
    Eigen::Matrix<S, 2, kN> shifted;
    shifted.template leftCols<kN - 1>() = plan.template rightCols<kN - 1>();
    shifted.col(kN - 1) = plan.col(kN - 1);
    q0 = nmpc.states().col(0);
    u_prev = nmpc.command();
    ref = reference_at(S(solve) * p.step);
    info = nmpc.solve(q0, ref, u_prev);
    ASSERT_TRUE(info.usable()) << solve;
    const S start_cost = nmpc.cost(q0, ref, u_prev, shifted);
    EXPECT_NEAR(double(info.cost), double(start_cost), double(tol) * (1 + double(start_cost))) << solve;
    // A different start would show: the cold start's cost is another number.
    EXPECT_GT(std::abs(double(nmpc.cost(q0, ref, u_prev, ref.inputs) - start_cost)), 1e2 * double(tol)) << solve;
  }
  nmpc.reset();
  info = nmpc.solve(q0, ref, u_prev);
  EXPECT_NEAR(double(info.cost), double(nmpc.cost(q0, ref, u_prev, ref.inputs)), double(tol) * (1 + double(info.cost)));
}

// In closed loop on the circle (control period 10 ms, a solve every 50 ms, the robot the RK4
// unicycle driven by the command), starting off the reference with tight limits: every period the
// command and every plan meet the bounds and the rate bounds exactly (from the last command), no
// solve needs more than its iteration bounds, no command is held, no solve or step allocates, and
// the robot ends on the reference.
TYPED_TEST(NmpcRtiTest, ClosedLoopMeetsTheBoundsEveryPeriod) {
  using S = TypeParam;
  NmpcParams<S> p = params<S>();
  p.limits.v_max = S(0.6);
  p.limits.omega_max = S(1);
  p.limits.accel_max = S(1);
  p.limits.alpha_max = S(4);
  p.sqp_iterations = 2;
  p.qp_iterations = 40;
  NmpcRtiPlanner<S, kN> planner(p);
  const CircularTrajectory<S> circle(Vec2<S>::Zero(), S(1.5), S(0.5));
  const S dt = S(0.01);
  Vec3<S> q = circle.sample(S(0)).pose + Vec3<S>(S(-0.4), S(0.3), S(-0.6));
  planner.reset(Vec2<S>::Zero());
  Vec2<S> last_solved = Vec2<S>::Zero(), command;
  long last_solves = 0;
  int max_qp = 0, max_sqp = 0;
  test::NoAllocationScope guard;
  for (int k = 0; k < 2000; ++k) {  // 20 s: a lap of the 1.5 m circle at 0.5 m/s and a bit
    const Status s = planner.step(circle, S(k) * dt, q, dt, command);
    ASSERT_EQ(s, Status::ok) << "period " << k;
    ASSERT_TRUE(all_finite(command));
    if (planner.solves() != last_solves) {
      last_solves = planner.solves();
      const NmpcSolveInfo<S>& info = planner.last_solve();
      ASSERT_TRUE(info.usable()) << k;
      max_qp = std::max(max_qp, info.qp_iterations);
      max_sqp = std::max(max_sqp, info.sqp_iterations);
      EXPECT_LE(info.qp_iterations, p.sqp_iterations * p.qp_iterations);
      EXPECT_LE(info.sqp_iterations, p.sqp_iterations);
      expect_feasible(p, planner.solver().inputs(), last_solved, std::is_same<S, double>::value ? 1e-12 : 1e-6,
                      "period " + std::to_string(k));
      last_solved = command;
    }
    EXPECT_EQ(command, last_solved) << k;  // held between solves
    Vec3<S> next;
    unicycle_rk4_step(q, command, dt, next);
    q = next;
  }
  EXPECT_EQ(guard.allocations(), 0);
  EXPECT_EQ(planner.solves(), 400);
  const Vec3<S> r = circle.sample(S(20)).pose;
  EXPECT_LT((q.template head<2>() - r.template head<2>()).norm(), S(0.02));
  EXPECT_GT(max_qp, 1);
  this->RecordProperty("max_qp_iterations", max_qp);
}

// The iteration bound: a QP that stops at qp_iterations fails the solve, which leaves the plan as
// it started and reports it; the planner holds the last command (Status::command_held) and solves
// cold next time; the iterations taken never exceed sqp_iterations × qp_iterations.
TYPED_TEST(NmpcRtiTest, TheIterationBoundHoldsTheCommand) {
  using S = TypeParam;
  NmpcParams<S> p = params<S>();
  p.qp_iterations = 2;
  p.sqp_iterations = 3;
  NmpcRti<S, kN> nmpc(p);
  const Vec3<S> q0(S(0.3), S(0.2), S(0.5));
  const NmpcReference<S, kN> ref = rollout<S>(Vec3<S>::Zero(), feasible_inputs<S>(), p.step);
  const NmpcSolveInfo<S> info = nmpc.solve(q0, ref, Vec2<S>::Zero());
  EXPECT_EQ(info.status, NmpcSolveStatus::qp_failed);
  EXPECT_FALSE(info.usable());
  EXPECT_EQ(info.sqp_iterations, 1);
  EXPECT_EQ(info.qp_iterations, 2);
  Eigen::Matrix<S, 2, kN> start;  // the cold start: the reference inputs clipped (inside the box here)
  start = ref.inputs;
  EXPECT_EQ(nmpc.inputs(), start);

  NmpcRtiPlanner<S, kN> planner(p);
  const CircularTrajectory<S> circle(Vec2<S>::Zero(), S(1.5), S(0.5));
  const Vec2<S> before(S(0.3), S(0.1));
  planner.reset(before);
  Vec2<S> command;
  EXPECT_EQ(planner.step(circle, S(0), Vec3<S>(S(1), S(-1), S(0)), S(0.01), command), Status::command_held);
  EXPECT_EQ(command, before);
  EXPECT_EQ(planner.step(circle, S(0.01), Vec3<S>(S(1), S(-1), S(0)), S(0.01), command), Status::command_held);
  EXPECT_EQ(command, before);

  // Enough iterations: the same problem solves, within the bounds.
  p.qp_iterations = 40;
  NmpcRti<S, kN> enough(p);
  const NmpcSolveInfo<S> ok = enough.solve(q0, ref, Vec2<S>::Zero());
  EXPECT_TRUE(ok.usable());
  EXPECT_LE(ok.qp_iterations, p.sqp_iterations * p.qp_iterations);
  EXPECT_LE(ok.sqp_iterations, p.sqp_iterations);
}

// Bad input: a status and nothing changed, never a non-finite command.
TYPED_TEST(NmpcRtiTest, BadInputGivesAStatus) {
  using S = TypeParam;
  const NmpcParams<S> p = params<S>();
  NmpcRti<S, kN> nmpc(p);
  const NmpcReference<S, kN> ref = rollout<S>(Vec3<S>::Zero(), feasible_inputs<S>(), p.step);
  ASSERT_TRUE(nmpc.solve(Vec3<S>::Zero(), ref, Vec2<S>::Zero()).usable());
  const Eigen::Matrix<S, 2, kN> plan = nmpc.inputs();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  EXPECT_EQ(nmpc.solve(Vec3<S>(nan, S(0), S(0)), ref, Vec2<S>::Zero()).status, NmpcSolveStatus::invalid_input);
  NmpcReference<S, kN> bad = ref;
  bad.poses(1, 7) = std::numeric_limits<S>::infinity();
  EXPECT_EQ(nmpc.solve(Vec3<S>::Zero(), bad, Vec2<S>::Zero()).status, NmpcSolveStatus::invalid_input);
  EXPECT_EQ(nmpc.solve(Vec3<S>::Zero(), ref, Vec2<S>(nan, S(0))).status, NmpcSolveStatus::invalid_input);
  EXPECT_EQ(nmpc.inputs(), plan);

  NmpcRtiPlanner<S, kN> planner(p);
  const CircularTrajectory<S> circle;
  Vec2<S> command;
  planner.reset(Vec2<S>(S(0.2), S(0)));
  EXPECT_EQ(planner.step(circle, S(0), Vec3<S>(nan, S(0), S(0)), S(0.01), command), Status::fault_invalid_input);
  EXPECT_EQ(command, Vec2<S>(S(0.2), S(0)));
  EXPECT_EQ(planner.step(circle, S(0), Vec3<S>::Zero(), S(0), command), Status::fault_invalid_dt);
  EXPECT_EQ(planner.step(circle, nan, Vec3<S>::Zero(), S(0.01), command), Status::fault_invalid_input);
  EXPECT_EQ(planner.solves(), 0);
}

TYPED_TEST(NmpcRtiTest, InvalidParametersThrowNamingTheKey) {
  using S = TypeParam;
  NmpcParams<S> p = params<S>();
  p.step = S(0);
  EXPECT_THROW((NmpcRti<S, kN>(p)), InvalidParameter);
  p = params<S>();
  p.qp_iterations = 0;
  try {
    NmpcRti<S, kN> nmpc(p);
    ADD_FAILURE() << "no throw";
  } catch (const InvalidParameter& e) {
    EXPECT_EQ(e.key(), "controller.nmpc.rti.qp_iterations");
  }
  p = params<S>();
  p.speed_weight = S(0);
  p.acceleration_weight = S(0);
  EXPECT_EQ(std::string(p.validate().key), "controller.nmpc.weights.speed");
}

TYPED_TEST(NmpcRtiTest, ASolveAllocatesNothing) {
  using S = TypeParam;
  NmpcParams<S> p = params<S>();
  p.sqp_iterations = 3;
  NmpcRti<S, kN> nmpc(p);
  const NmpcReference<S, kN> ref = rollout<S>(Vec3<S>::Zero(), feasible_inputs<S>(), p.step);
  test::NoAllocationScope guard;
  const NmpcSolveInfo<S> a = nmpc.solve(Vec3<S>(S(0.2), S(0.1), S(0.3)), ref, Vec2<S>::Zero());
  const NmpcSolveInfo<S> b = nmpc.solve(Vec3<S>(S(0.2), S(0.1), S(0.3)), ref, nmpc.command());  // warm
  EXPECT_EQ(guard.allocations(), 0);
  EXPECT_TRUE(a.usable());
  EXPECT_TRUE(b.usable());
}

}  // namespace
}  // namespace backstep
