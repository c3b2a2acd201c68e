// Computed-torque back-stepping, model-based and neural (computed_torque.hpp):
// the designed error decay on the exact model, the tuning law against its
// formula and finite differences, faults, convergence on the paper's
// scenarios, bounded weights, and the comparison under model mismatch.
#include "test_support.hpp"

#include <cstring>

#include "backstep/computed_torque.hpp"
#include "backstep/scenario.hpp"

namespace backstep {
namespace {

template <class Scalar>
class ComputedTorqueTyped : public ::testing::Test {};
TYPED_TEST_SUITE(ComputedTorqueTyped, test::Scalars);

template <class S>
ReferenceSample<S> random_reference(test::Rng& rng) {
  ReferenceSample<S> r;
  r.pose << S(rng.uniform(-1, 1)), S(rng.uniform(-1, 1)), S(rng.uniform(-3, 3));
  r.v = S(rng.uniform(0.1, 1.0));
  r.omega = S(rng.uniform(-1, 1));
  return r;
}

template <class S>
PlantState<S> random_state(test::Rng& rng) {
  PlantState<S> s;
  s << S(rng.uniform(-1, 1)), S(rng.uniform(-1, 1)), S(rng.uniform(-3, 3)), S(rng.uniform(-1, 1)),
      S(rng.uniform(-2, 2));
  return s;
}

template <class S>
bool bitwise_equal(const S* a, const S* b, int n) {
  return std::memcmp(a, b, sizeof(S) * std::size_t(n)) == 0;
}

// ---------------------------------------------------------------------------
// computed-torque

// On the exact model the closed velocity loop is η̇ = v̇_c + K₄ e_c, i.e.
// ė_c = −K₄ e_c. The plant side is the general Lagrange form (an independent
// route from the ReducedDynamics the controller inverts), with and without
// friction that the model knows about.
TYPED_TEST(ComputedTorqueTyped, ExactModelGivesTheDesignedErrorDecay) {
  using S = TypeParam;
  test::Rng rng(7);
  for (const double friction : {0.0, 0.05}) {
    ComputedTorqueParams<S> p;
    p.model.com_offset = S(0.08);  // a visible Coriolis term
    p.loop.k4 << S(25), S(40);
    p.loop.model_viscous_friction = S(friction);
    p.torque_max = S(1e9);  // unsaturated
    p.limits.accel_max = p.limits.alpha_max = std::numeric_limits<S>::infinity();
    WheelFriction<S> plant_friction;
    plant_friction.viscous = S(friction);
    ComputedTorqueController<S> c(p);
    for (int trial = 0; trial < 50; ++trial) {
      const PlantState<S> x = random_state<S>(rng);
      PlantState<S> previous = x;
      previous.template tail<2>() += Vec2<S>(S(rng.uniform(-0.1, 0.1)), S(rng.uniform(-0.3, 0.3)));
      c.reset(previous);  // gives v̇_c a non-zero value
      ControlOutput<S> out;
      const Status s = c.step(random_reference<S>(rng), x, S(0.01), out);
      ASSERT_FALSE(is_fault(s));
      ASSERT_FALSE(has(s, Status::torque_saturated));
      const Vec2<S> eta = x.template tail<2>();
      const Vec2<S> e_c = out.command - eta;
      EXPECT_TRUE(out.velocity_error.isApprox(e_c));
      const Vec2<S> target = c.kinematic_output().command_rate + p.loop.k4.cwiseProduct(e_c);
      const Vec2<S> eta_dot = lagrange::acceleration(p.model, plant_friction, x[2], eta, out.torque);
      // Relative to the size of the terms that cancel: the commanded and the
      // velocity-dependent accelerations.
      const ReducedDynamics<S> d(p.model, plant_friction);
      const double scale = double(target.norm()) +
                           double((d.mass_matrix_inverse() * (eta[1] * d.coriolis_factor() + d.friction_matrix()) * eta).norm());
      EXPECT_LE(double((eta_dot - target).norm()), test::roundoff<S>() * scale)
          << "friction " << friction << " trial " << trial;
      EXPECT_EQ(out.gains, p.gains.vector());
    }
  }
}

TYPED_TEST(ComputedTorqueTyped, SaturatesPerWheelKeepingCurvature) {
  using S = TypeParam;
  ComputedTorqueParams<S> p;
  p.torque_max = S(1);
  ComputedTorqueController<S> c(p);
  c.reset(PlantState<S>::Zero());
  ReferenceSample<S> ref;
  ref.pose << S(1), S(0.5), S(0);
  ref.v = S(0.5);
  ref.omega = S(0.3);
  ControlOutput<S> out;
  const Status s = c.step(ref, PlantState<S>::Zero(), S(0.01), out);
  ASSERT_TRUE(has(s, Status::torque_saturated));
  const Vec2<S> u = c.unsaturated_torque();
  EXPECT_NEAR(double(out.torque.cwiseAbs().maxCoeff()), 1.0, 1e-6);
  EXPECT_NEAR(double(out.torque[0] * u[1]), double(out.torque[1] * u[0]), 1e-5 * double(u.norm()));
}

// ---------------------------------------------------------------------------
// nn-computed-torque: the network and its tuning law

using Net = FierroLewisNet<double, 6, 10, 2>;

Net random_net(unsigned seed) {
  test::Rng rng(seed);
  Net net(seed, 0.0);
  Net::WeightsV V;
  Net::WeightsW W;
  for (int i = 0; i < V.rows(); ++i)
    for (int j = 0; j < V.cols(); ++j) V(i, j) = rng.uniform(-1, 1);
  for (int i = 0; i < W.rows(); ++i)
    for (int j = 0; j < W.cols(); ++j) W(i, j) = rng.uniform(-2, 2);
  net.set_weights(V, W);
  return net;
}

Net::Input random_input(test::Rng& rng) {
  Net::Input x;
  for (int i = 0; i < 6; ++i) x[i] = rng.uniform(-1.5, 1.5);
  return x;
}

TEST(FierroLewisNet, ForwardMatchesSigmoidNet) {
  test::Rng rng(3);
  Net net = random_net(11);
  auto reference = net.to_sigmoid_net();
  for (int k = 0; k < 20; ++k) {
    const Net::Input x = random_input(rng);
    ASSERT_EQ(net.forward(x), Status::ok);
    ASSERT_EQ(reference.forward(x), Status::ok);
    EXPECT_LE((net.output() - reference.output()).norm(), 1e-14 * (1 + reference.output().norm()));
  }
}

TEST(FierroLewisNet, StartsWithZeroOutputWeightsAndSeededHiddenWeights) {
  const Net a(5, 0.0), b(5, 0.0), c(6, 0.0);
  EXPECT_EQ(a.W().norm(), 0.0);
  EXPECT_GT(a.V().norm(), 0.0);
  EXPECT_LE(a.V().cwiseAbs().maxCoeff(), 1 / std::sqrt(6.0));  // Xavier-like ±1/√In
  EXPECT_EQ(a.V(), b.V());
  EXPECT_NE(a.V(), c.V());
}

// The backprop parts of the law are gradients of L = ½‖t − y‖² with the
// pseudo-target t = y + e (e plays the output error, as the tracking error
// does in the closed loop): F σ̂ eᵀ = −F ∂L/∂Ŵ and G x̄ (σ̂'ᵀŴe)ᵀ = −G ∂L/∂V̂.
// The correction term −F σ̂'V̂ᵀx̄ eᵀ is −F (∂σ̂(λV̂ᵀx̄)/∂λ at λ = 1) eᵀ. All
// three by central differences.
TEST(FierroLewisNet, TuningLawTermsAgainstFiniteDifferences) {
  test::Rng rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    Net net = random_net(100 + unsigned(trial));
    const Net::Input x = random_input(rng);
    const Net::Output e(rng.uniform(-1, 1), rng.uniform(-1, 1));
    ASSERT_EQ(net.forward(x), Status::ok);
    const Net::Output target = net.output() + e;
    const FierroLewisTuning<double> t{1.0, 1.0, 0.0, 1e9, 1e9};  // F = G = I, κ = 0
    Net::WeightsV dV;
    Net::WeightsW dW;
    net.derivatives(e, t, dV, dW);

    const auto loss = [&](const Net::WeightsV& V, const Net::WeightsW& W) {
      Net n = net;
      n.set_weights(V, W);
      n.forward(x);
      return 0.5 * (target - n.output()).squaredNorm();
    };
    const double h = 1e-6;
    Net::WeightsV gV;
    Net::WeightsW gW;
    for (int i = 0; i < gV.rows(); ++i)
      for (int j = 0; j < gV.cols(); ++j) {
        Net::WeightsV p = net.V(), m = net.V();
        p(i, j) += h;
        m(i, j) -= h;
        gV(i, j) = -(loss(p, net.W()) - loss(m, net.W())) / (2 * h);
      }
    for (int i = 0; i < gW.rows(); ++i)
      for (int j = 0; j < gW.cols(); ++j) {
        Net::WeightsW p = net.W(), m = net.W();
        p(i, j) += h;
        m(i, j) -= h;
        gW(i, j) = -(loss(net.V(), p) - loss(net.V(), m)) / (2 * h);
      }
    // ∂σ̂(λ V̂ᵀ x̄)/∂λ: scale V, read the hidden layer.
    const auto hidden = [&](double lambda) {
      Net n = net;
      n.set_weights(lambda * net.V(), net.W());
      n.forward(x);
      return Net::HiddenBar(n.hidden_bar());
    };
    const Net::HiddenBar dsigma_dlambda = (hidden(1 + h) - hidden(1 - h)) / (2 * h);
    EXPECT_NEAR(dsigma_dlambda[0], 0.0, 1e-12);  // the bias unit does not depend on V
    const Net::WeightsW expected_dW = gW - e * dsigma_dlambda.transpose();
    EXPECT_LE((dV - gV).norm(), 1e-7 * (1 + gV.norm())) << trial;
    EXPECT_LE((dW - expected_dW).norm(), 1e-7 * (1 + expected_dW.norm())) << trial;
  }
}

// One controller step against the law written out entry by entry.
TYPED_TEST(ComputedTorqueTyped, OneStepOfTheTuningLawMatchesTheFormula) {
  using S = TypeParam;
  test::Rng rng(9);
  NnComputedTorqueParams<S> p;
  p.torque_max = S(1e6);
  p.loop.tuning = {S(7), S(3), S(0.4), S(1e6), S(1e6)};
  p.loop.k_z = S(0.05);
  p.loop.z_m = S(4);
  using C = NnComputedTorqueController<S>;
  C c(p);
  typename C::Net::WeightsV V0;
  typename C::Net::WeightsW W0;
  for (int i = 0; i < V0.rows(); ++i)
    for (int j = 0; j < V0.cols(); ++j) V0(i, j) = S(rng.uniform(-1, 1));
  for (int i = 0; i < W0.rows(); ++i)
    for (int j = 0; j < W0.cols(); ++j) W0(i, j) = S(rng.uniform(-1, 1));
  c.set_weights(V0, W0);
  const PlantState<S> x = random_state<S>(rng);
  PlantState<S> previous = x;
  previous.template tail<2>() += Vec2<S>(S(0.02), S(-0.1));
  c.reset(previous);
  ControlOutput<S> out;
  const S dt = S(0.01);
  ASSERT_FALSE(is_fault(c.step(random_reference<S>(rng), x, dt, out)));
  ASSERT_TRUE(c.last_step_tuned());

  // The input, as documented.
  const auto& l = p.loop;
  const auto& k = c.kinematic_output();
  const double xb[7] = {1,
                        double(x[3] / l.speed_scale),
                        double(x[4] / l.turn_scale),
                        double(k.command[0] / l.speed_scale),
                        double(k.command[1] / l.turn_scale),
                        double(k.command_rate[0] / l.accel_scale),
                        double(k.command_rate[1] / l.alpha_scale)};
  for (int j = 0; j < 7; ++j) EXPECT_NEAR(double(c.net().input_bar()[j]), xb[j], 1e-6) << j;
  // e_w = T e_c.
  const double R = double(p.geometry.wheel_radius), L = double(p.geometry.half_track);
  const double ev = double(out.velocity_error[0]), ew = double(out.velocity_error[1]);
  const double e[2] = {(ev + L * ew) / R, (ev - L * ew) / R};
  EXPECT_NEAR(double(c.wheel_velocity_error()[0]), e[0], 1e-5 * (1 + std::abs(e[0])));
  EXPECT_NEAR(double(c.wheel_velocity_error()[1]), e[1], 1e-5 * (1 + std::abs(e[1])));

  // The formula, in double from the controller's own (Scalar) e_w and x̄ so
  // that only the law is compared.
  const double E[2] = {double(c.wheel_velocity_error()[0]), double(c.wheel_velocity_error()[1])};
  double X[7];
  for (int j = 0; j < 7; ++j) X[j] = double(c.net().input_bar()[j]);
  const double en = std::sqrt(E[0] * E[0] + E[1] * E[1]);
  const double f = double(l.tuning.f), g = double(l.tuning.g), kappa = double(l.tuning.kappa);
  double b[10], sig[10], dsig[10];
  for (int h = 0; h < 10; ++h) {
    b[h] = 0;
    for (int j = 0; j < 7; ++j) b[h] += double(V0(h, j)) * X[j];
    sig[h] = 1 / (1 + std::exp(-b[h]));
    dsig[h] = sig[h] * (1 - sig[h]);
  }
  double norm2 = 0;
  for (int i = 0; i < V0.size(); ++i) norm2 += double(V0.data()[i]) * double(V0.data()[i]);
  for (int i = 0; i < W0.size(); ++i) norm2 += double(W0.data()[i]) * double(W0.data()[i]);
  const double tol = std::is_same<S, double>::value ? 1e-12 : 2e-5;
  for (int o = 0; o < 2; ++o) {
    // Torque: τ = f̂ + K_w e_w + K_z (‖Ẑ‖_F + Z_M) e_w.
    double fhat = double(W0(o, 0));
    for (int h = 0; h < 10; ++h) fhat += double(W0(o, h + 1)) * sig[h];
    const double tau = fhat + double(l.k4[o]) * E[o] + double(l.k_z) * (std::sqrt(norm2) + double(l.z_m)) * E[o];
    EXPECT_NEAR(double(out.torque[o]), tau, tol * 100 * (1 + std::abs(tau))) << o;
    // Ŵ̇ = F σ̂ eᵀ − F σ̂' V̂ᵀ x̄ eᵀ − κ F ‖e‖ Ŵ (rows of W are columns of Ŵ).
    for (int h = 0; h <= 10; ++h) {
      const double s_h = h == 0 ? 1.0 : sig[h - 1];
      const double corr = h == 0 ? 0.0 : dsig[h - 1] * b[h - 1];
      const double w_dot = f * (s_h * E[o] - corr * E[o] - kappa * en * double(W0(o, h)));
      const double expected = double(W0(o, h)) + double(dt) * w_dot;
      EXPECT_NEAR(double(c.net().W()(o, h)), expected, tol * (1 + std::abs(expected))) << o << "," << h;
    }
  }
  // V̂̇ = G x̄ (σ̂'ᵀ Ŵ e)ᵀ − κ G ‖e‖ V̂.
  for (int h = 0; h < 10; ++h) {
    const double back = dsig[h] * (double(W0(0, h + 1)) * E[0] + double(W0(1, h + 1)) * E[1]);
    for (int j = 0; j < 7; ++j) {
      const double v_dot = g * (X[j] * back - kappa * en * double(V0(h, j)));
      const double expected = double(V0(h, j)) + double(dt) * v_dot;
      EXPECT_NEAR(double(c.net().V()(h, j)), expected, tol * (1 + std::abs(expected))) << h << "," << j;
    }
  }
}

TEST(FierroLewisNet, ProjectionBoundsTheWeights) {
  Net net = random_net(21);
  test::Rng rng(2);
  const FierroLewisTuning<double> t{1e4, 1e4, 0.0, 3.0, 2.0};
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(net.forward(random_input(rng)), Status::ok);
    ASSERT_EQ(net.tune(Net::Output(5, -5), 0.01, t), Status::ok);
    EXPECT_LE(net.W().norm(), 3.0 * (1 + 1e-12));
    EXPECT_LE(net.V().norm(), 2.0 * (1 + 1e-12));
  }
  EXPECT_TRUE(net.last_tune_projected());
}

// ---------------------------------------------------------------------------
// Faults: zero torque, weights and rate limiter untouched. A controller that
// sees faults interleaved with valid steps ends bitwise where one that saw
// only the valid steps does.

template <class S, class C>
void check_faults(C& faulted, C& clean) {
  test::Rng rng(13);
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  PlantState<S> x = random_state<S>(rng);
  faulted.reset(x);
  clean.reset(x);
  for (int k = 0; k < 30; ++k) {
    const ReferenceSample<S> ref = random_reference<S>(rng);
    x = random_state<S>(rng);
    ControlOutput<S> a, b;
    // Faulty inputs first.
    for (int i = 0; i < 5; ++i) {
      PlantState<S> bad = x;
      bad[i] = (k % 2) ? nan : inf;
      a.torque.setConstant(S(1));
      const Status s = faulted.step(ref, bad, S(0.01), a);
      EXPECT_TRUE(has(s, Status::fault_invalid_input)) << i;
      EXPECT_EQ(a.torque, Vec2<S>::Zero());
    }
    for (const S dt : {S(0), S(-0.01), nan, inf}) {
      a.torque.setConstant(S(1));
      const Status s = faulted.step(ref, x, dt, a);
      EXPECT_TRUE(has(s, Status::fault_invalid_dt)) << dt;
      EXPECT_EQ(a.torque, Vec2<S>::Zero());
    }
    for (int i = 0; i < 3; ++i) {
      ReferenceSample<S> bad = ref;
      if (i < 2) bad.pose[i * 2] = nan;
      else bad.v = inf;
      a.torque.setConstant(S(1));
      EXPECT_TRUE(has(faulted.step(bad, x, S(0.01), a), Status::fault_invalid_input)) << i;
      EXPECT_EQ(a.torque, Vec2<S>::Zero());
    }
    // Then the valid step, on both.
    const Status sa = faulted.step(ref, x, S(0.01), a), sb = clean.step(ref, x, S(0.01), b);
    ASSERT_EQ(sa, sb);
    ASSERT_FALSE(is_fault(sa));
    EXPECT_TRUE(bitwise_equal(a.torque.data(), b.torque.data(), 2)) << k;
    EXPECT_TRUE(bitwise_equal(a.command.data(), b.command.data(), 2)) << k;
  }
}

TYPED_TEST(ComputedTorqueTyped, FaultsGiveZeroTorqueAndLeaveTheStateAlone) {
  using S = TypeParam;
  {
    ComputedTorqueController<S> a, b;
    check_faults<S>(a, b);
  }
  {
    NnComputedTorqueController<S> a, b;
    check_faults<S>(a, b);
    const auto& na = a.net();
    const auto& nb = b.net();
    EXPECT_TRUE(bitwise_equal(na.V().data(), nb.V().data(), int(na.V().size())));
    EXPECT_TRUE(bitwise_equal(na.W().data(), nb.W().data(), int(na.W().size())));
    EXPECT_GT(na.W().norm(), S(0));  // it did learn on the valid steps
  }
}

TYPED_TEST(ComputedTorqueTyped, ResetRestoresTheInitialWeights) {
  using S = TypeParam;
  NnComputedTorqueController<S> c;
  const auto V0 = c.net().V();
  ScenarioRun<S> run(paper_scenario("circular_mismatch"), "nn-computed-torque");
  auto& nn = dynamic_cast<NnComputedTorqueController<S>&>(run.controller());
  for (int k = 0; k < 200; ++k) run.simulation().step();
  EXPECT_GT(nn.net().W().norm(), S(0));
  run.simulation().reset();
  EXPECT_EQ(nn.net().W().norm(), S(0));
  EXPECT_EQ(nn.net().V(), V0);
}

TEST(ComputedTorqueValidation, NamesTheKey) {
  ComputedTorqueParams<double> p;
  p.loop.k4[1] = 0;
  try {
    ComputedTorqueController<double> c(p);
    FAIL();
  } catch (const InvalidParameter& e) {
    EXPECT_EQ(e.key(), "controller.computed_torque.k4_omega");
  }
  NnComputedTorqueParams<double> q;
  q.loop.tuning.kappa = -1;
  try {
    NnComputedTorqueController<double> c(q);
    FAIL();
  } catch (const InvalidParameter& e) {
    EXPECT_EQ(e.key(), "controller.nn_computed_torque.kappa");
  }
  q = {};
  q.loop.accel_scale = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(NnComputedTorqueController<double>{q}, InvalidParameter);
}

TEST(ComputedTorqueFactory, BuildsBothByName) {
  const ScenarioConfig s = paper_scenario("circular");
  EXPECT_STREQ(make_controller<double>(s, "computed-torque")->name(), "computed-torque");
  EXPECT_STREQ(make_controller<float>(s, "nn-computed-torque")->name(), "nn-computed-torque");
}

// ---------------------------------------------------------------------------
// Closed loop

struct RunResult {
  double iae = 0, final_error = 0, steady_rms = 0;
  long faults = 0;
  bool finite = true;
};

template <class S>
RunResult run(const ScenarioConfig& s, const std::string& controller) {
  ScenarioRun<S> r(s, controller);
  RunResult out;
  out.faults = r.simulation().run();
  for (const LogRow<S>& row : r.simulation().log()) {
    const S* v = &row.t;
    for (int i = 0; i < kLogColumns; ++i) out.finite = out.finite && std::isfinite(double(v[i]));
  }
  const Metrics m = r.simulation().metrics();
  const auto& last = r.simulation().log().back();
  out.iae = m.position_iae;
  out.steady_rms = m.position_steady_rms;
  out.final_error = std::hypot(double(last.e_x), double(last.e_y));
  return out;
}

ScenarioConfig detuned(ScenarioConfig s) {
  s.controller.backstepping.gains = {1, 5, 2};
  return s;
}

// The final position error, and the RMS over the last 20 % of the run.
// The rectangle turns its last corner at 22 s, inside that window, so its
// steady-state RMS measures the recovery from the corner (the PD loop's is
// the same size); the bound there is the PD loop's value with a margin.
TYPED_TEST(ComputedTorqueTyped, TracksThePaperScenarios) {
  using S = TypeParam;
  for (const std::string& name : paper_scenario_names()) {
    const RunResult pd = run<S>(paper_scenario(name), "fixed");
    for (const char* c : {"computed-torque", "nn-computed-torque"}) {
      const RunResult r = run<S>(paper_scenario(name), c);
      std::printf("%-12s %-19s final position error %.6f m, steady-state RMS %.6f m (fixed: %.6f, %.6f)\n",
                  name.c_str(), c, r.final_error, r.steady_rms, pd.final_error, pd.steady_rms);
      EXPECT_EQ(r.faults, 0) << name << " " << c;
      EXPECT_TRUE(r.finite) << name << " " << c;
      EXPECT_LT(r.final_error, 0.005) << name << " " << c;
      EXPECT_LT(r.steady_rms, name == "rectangular" ? 1.2 * pd.steady_rms : 0.005) << name << " " << c;
    }
  }
}

// Ten times the scenario's length under friction, disturbance and the
// heavier plant: the weights stay well inside the projection bounds (the κ
// term bounds them) and the tracking error stays small.
TEST(NnComputedTorque, WeightsStayBoundedOnALongRun) {
  ScenarioConfig s = paper_scenario("circular_mismatch");
  s.duration = 400;
  ScenarioRun<double> r(s, "nn-computed-torque");
  auto& c = dynamic_cast<NnComputedTorqueController<double>&>(r.controller());
  const auto& t = s.controller.nn_computed_torque.tuning;
  double max_w = 0, max_v = 0, max_late_error = 0;
  long projected = 0;
  while (!r.simulation().done()) {
    r.simulation().step();
    max_w = std::max(max_w, c.net().W().norm());
    max_v = std::max(max_v, c.net().V().norm());
    projected += c.net().last_tune_projected() ? 1 : 0;
    const auto& row = r.simulation().log().back();
    if (row.t > 40) max_late_error = std::max(max_late_error, std::hypot(row.e_x, row.e_y));
  }
  std::printf("400 s circular_mismatch: max |W|_F %.3f, max |V|_F %.3f, projected %ld periods, "
              "max position error after 40 s %.5f m\n",
              max_w, max_v, projected, max_late_error);
  EXPECT_EQ(r.simulation().faults(), 0);
  EXPECT_EQ(projected, 0);
  EXPECT_LT(max_w, 0.5 * t.w_max);
  EXPECT_LT(max_v, 0.5 * t.v_max);
  EXPECT_LT(max_late_error, 0.005);
}

// Learning rates 100× the defaults: the projection keeps the weights bounded
// and nothing goes non-finite.
TEST(NnComputedTorque, HundredfoldLearningRatesStayBounded) {
  ScenarioConfig s = paper_scenario("circular_mismatch");
  auto& t = s.controller.nn_computed_torque.tuning;
  t.f *= 100;
  t.g *= 100;
  ScenarioRun<double> r(s, "nn-computed-torque");
  auto& c = dynamic_cast<NnComputedTorqueController<double>&>(r.controller());
  bool bounded = true;
  while (!r.simulation().done()) {
    r.simulation().step();
    bounded = bounded && c.net().W().norm() <= t.w_max * (1 + 1e-12) && c.net().V().norm() <= t.v_max * (1 + 1e-12);
  }
  const auto& last = r.simulation().log().back();
  std::printf("100x learning rates: final position error %.4f m\n", std::hypot(last.e_x, last.e_y));
  EXPECT_TRUE(bounded);
  EXPECT_EQ(r.simulation().faults(), 0);
  EXPECT_TRUE(std::isfinite(last.e_x) && std::isfinite(last.tau_r));
}

// The comparison. Printed for every scenario with the paper's and the
// detuned gains; asserted where it is the claim: under model mismatch the
// network, knowing only R and L, tracks better than the nominal model's
// computed torque and than the PD loop.
TEST(ComputedTorqueClaims, NetworkBeatsNominalModelAndPdUnderMismatch) {
  std::vector<std::string> names = paper_scenario_names();
  names.push_back("circular_mismatch");
  for (bool det : {false, true}) {
    for (const std::string& name : names) {
      ScenarioConfig s = paper_scenario(name);
      if (det) s = detuned(s);
      const double fixed = run<double>(s, "fixed").iae, ct = run<double>(s, "computed-torque").iae,
                   nn = run<double>(s, "nn-computed-torque").iae;
      std::printf("%-8s %-18s position IAE [m s]: fixed %.4f  computed-torque %.4f  nn-computed-torque %.4f\n",
                  det ? "detuned" : "paper", name.c_str(), fixed, ct, nn);
      if (name == "circular_mismatch") {
        EXPECT_LT(nn, ct) << (det ? "detuned" : "paper gains");
        EXPECT_LT(nn, fixed) << (det ? "detuned" : "paper gains");
      }
    }
  }
}

// The claim is not one tuned point: it holds for the network's learning
// rates from 0.1× to 10× the defaults, and for the model-based K₄ from 20
// to 100 1/s (a stiffer K₄ narrows the gap but does not close it).
TEST(ComputedTorqueClaims, HoldsAcrossLearningRatesAndK4) {
  const ScenarioConfig base = paper_scenario("circular_mismatch");
  const double fixed = run<double>(base, "fixed").iae;
  const double ct = run<double>(base, "computed-torque").iae;
  double nn_worst = 0;
  for (const double factor : {0.1, 0.3, 1.0, 3.0, 10.0}) {
    ScenarioConfig s = base;
    s.controller.nn_computed_torque.tuning.f *= factor;
    s.controller.nn_computed_torque.tuning.g *= factor;
    const RunResult r = run<double>(s, "nn-computed-torque");
    std::printf("circular_mismatch nn-computed-torque, learning rates x%-4g IAE %.4f (final error %.5f m)\n", factor,
                r.iae, r.final_error);
    EXPECT_EQ(r.faults, 0);
    EXPECT_LT(r.iae, std::min(fixed, ct)) << "x" << factor;
    nn_worst = std::max(nn_worst, r.iae);
  }
  for (const double k4 : {20.0, 30.0, 40.0, 60.0, 100.0}) {
    ScenarioConfig s = base;
    s.controller.computed_torque.k4.setConstant(k4);
    const double iae = run<double>(s, "computed-torque").iae;
    std::printf("circular_mismatch computed-torque, K4 = %5.1f 1/s: IAE %.4f\n", k4, iae);
    EXPECT_LT(run<double>(base, "nn-computed-torque").iae, iae) << "K4 " << k4;
  }
  // Without learning (F = G = 0) the network term is zero and the loop is
  // K_w plus the robust term: the learning is what beats the PD loop.
  ScenarioConfig s = base;
  s.controller.nn_computed_torque.tuning.f = s.controller.nn_computed_torque.tuning.g = 0;
  const double frozen = run<double>(s, "nn-computed-torque").iae;
  std::printf("circular_mismatch nn-computed-torque without learning: IAE %.4f (fixed %.4f, computed-torque %.4f)\n",
              frozen, fixed, ct);
  EXPECT_GT(frozen, run<double>(base, "nn-computed-torque").iae);
}

TYPED_TEST(ComputedTorqueTyped, StepsAllocateNothing) {
  using S = TypeParam;
  for (const char* c : {"computed-torque", "nn-computed-torque"}) {
    ScenarioRun<S> run(paper_scenario("circular_mismatch"), c);
    for (int k = 0; k < 10; ++k) run.simulation().step();
    test::NoAllocationScope guard;
    for (int k = 0; k < 500; ++k) run.simulation().step();
    EXPECT_EQ(guard.allocations(), 0) << c;
  }
}

}  // namespace
}  // namespace backstep
