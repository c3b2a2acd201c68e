// SigmoidNet (backstep/sigmoid_net.hpp) beyond its derivatives: training
// (SGD, momentum, weight decay, gradient clip, a teacher network),
// configuration checks, deterministic initialisation. (Faults, allocation,
// odd sizes: test_sigmoid_net_realtime.cpp.)

#include "support/sigmoid_net_testing.hpp"

namespace {

using namespace sigmoid_net_testing;

template <class T>
class SigmoidNetTraining : public ::testing::Test {};
TYPED_TEST_SUITE(SigmoidNetTraining, Scalars);

// ---- training ----

template <class Net>
void check_train_reduces_loss() {
  using S = typename Net::Output::Scalar;
  Net net = make_net<Net>();
  net.initialize(11, S(0));
  Rng rng(5);
  const auto x = rng.vector<typename Net::Input>(-1.0, 1.0);
  typename Net::Output t = rng.vector<typename Net::Output>(-0.8, 0.8);
  if constexpr (Net::kKind == OutputKind::scaled_sigmoid)  // inside the range
    t = (test_lo<S>() + test_hi<S>()) / S(2) + S(0.3) * (test_hi<S>() - test_lo<S>()).cwiseProduct(t);
  ASSERT_EQ(net.forward(x), Status::ok);
  const S l0 = net.loss(t);
  ASSERT_EQ(net.train(t, S(0.1)), Status::ok);
  ASSERT_EQ(net.forward(x), Status::ok);
  const S l1 = net.loss(t);
  EXPECT_LT(l1, l0);
  for (int k = 0; k < 300; ++k) {
    ASSERT_EQ(net.train(t, S(0.2)), Status::ok);
    ASSERT_EQ(net.forward(x), Status::ok);
  }
  EXPECT_LT(net.loss(t), S(1e-3) * l0);
}

TYPED_TEST(SigmoidNetTraining, TrainReducesLossOnFixedSample) {
  using S = TypeParam;
  check_train_reduces_loss<SigmoidNet<S, 4, 10, 3>>();
  check_train_reduces_loss<SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>>();
}

TYPED_TEST(SigmoidNetTraining, TrainWithoutValidForwardFaults) {
  using S = TypeParam;
  SigmoidNet<S, 4, 10, 3> net;
  const auto V0 = net.V();
  EXPECT_EQ(net.train(decltype(net)::Output::Zero()), Status::fault_invalid_input);
  net.forward(decltype(net)::Input::Ones());
  EXPECT_EQ(net.train(decltype(net)::Output::Zero()), Status::ok);
  // The activations belong to the old weights now.
  EXPECT_FALSE(net.has_forward());
  const auto V1 = net.V();
  EXPECT_EQ(net.train(decltype(net)::Output::Zero()), Status::fault_invalid_input);
  EXPECT_TRUE(net.V() == V1);
  EXPECT_FALSE(net.V() == V0);
}

/// Online SGD of a 4-16-3 student on a fixed random 4-6-3 teacher of the
/// same output kind, inputs uniform in [-1, 1]^4. Returns the RMS error on
/// held-out points divided by the RMS spread of the teacher's outputs.
template <class S, OutputKind K>
double teacher_student(int steps) {
  using Teacher = SigmoidNet<S, 4, 6, 3, K>;
  using Student = SigmoidNet<S, 4, 16, 3, K>;
  Teacher teacher = make_net<Teacher>();
  teacher.initialize(2024, S(1.5));
  TrainOptions<S> opts;
  opts.learning_rate = S(0.05);
  opts.momentum = S(0.9);
  opts.gradient_clip = S(10);
  Student student = make_net<Student>(opts);
  student.initialize(7, S(0));

  Rng rng(99);
  for (int k = 0; k < steps; ++k) {
    const auto x = rng.vector<typename Student::Input>(-1.0, 1.0);
    teacher.forward(x);
    student.forward(x);
    EXPECT_EQ(student.train(teacher.output()), Status::ok);
  }
  Rng test_rng(12345);
  const int n = 500;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Y(3, n), E(3, n);
  for (int k = 0; k < n; ++k) {
    const auto x = test_rng.vector<typename Student::Input>(-1.0, 1.0);
    teacher.forward(x);
    student.forward(x);
    Y.col(k) = teacher.output().template cast<double>();
    E.col(k) = (student.output() - teacher.output()).template cast<double>();
  }
  const Eigen::Vector3d mean = Y.rowwise().mean();
  const double spread = std::sqrt((Y.colwise() - mean).squaredNorm() / n);
  const double rms = std::sqrt(E.squaredNorm() / n);
  return rms / spread;
}

TYPED_TEST(SigmoidNetTraining, LearnsTeacherNetwork) {
  using S = TypeParam;
  const int steps = 100000;
  const double before_lin = teacher_student<S, OutputKind::linear>(0);
  const double after_lin = teacher_student<S, OutputKind::linear>(steps);
  const double before_sc = teacher_student<S, OutputKind::scaled_sigmoid>(0);
  const double after_sc = teacher_student<S, OutputKind::scaled_sigmoid>(steps);
  std::printf("  [teacher %s] relative RMS error: linear %.3f -> %.4f, scaled %.3f -> %.4f "
              "after %d steps (tol 0.05)\n",
              sizeof(S) == 8 ? "double" : "float", before_lin, after_lin, before_sc, after_sc,
              steps);
  EXPECT_GT(before_lin, 0.5);
  EXPECT_GT(before_sc, 0.5);
  EXPECT_LT(after_lin, 0.05);
  EXPECT_LT(after_sc, 0.05);
}

TYPED_TEST(SigmoidNetTraining, MomentumFollowsHeavyBallRecursion) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  TrainOptions<S> opts;
  opts.momentum = S(0.8);
  Net net(opts);
  net.initialize(3, S(0));
  const S eta = S(0.05);
  const typename Net::Input x(S(0.3), S(-0.2), S(0.9), S(-1.1));
  const typename Net::Output t(S(0.5), S(-0.5), S(1.0));

  typename Net::WeightsV g1V, g2V;
  typename Net::WeightsW g1W, g2W;
  const typename Net::WeightsV V0 = net.V();
  const typename Net::WeightsW W0 = net.W();
  net.forward(x);
  net.loss_gradient(t, g1V, g1W);
  ASSERT_EQ(net.train(t, eta), Status::ok);
  const typename Net::WeightsV V1 = net.V();
  const typename Net::WeightsW W1 = net.W();
  // First step has zero velocity: plain SGD.
  EXPECT_LE((V1 - (V0 - eta * g1V)).cwiseAbs().maxCoeff(), Tol<S>::step);
  EXPECT_LE((W1 - (W0 - eta * g1W)).cwiseAbs().maxCoeff(), Tol<S>::step);
  net.forward(x);
  net.loss_gradient(t, g2V, g2W);
  ASSERT_EQ(net.train(t, eta), Status::ok);
  const typename Net::WeightsV V2e = V1 + S(0.8) * (V1 - V0) - eta * g2V;
  const typename Net::WeightsW W2e = W1 + S(0.8) * (W1 - W0) - eta * g2W;
  EXPECT_LE((net.V() - V2e).cwiseAbs().maxCoeff(), 4 * Tol<S>::step);
  EXPECT_LE((net.W() - W2e).cwiseAbs().maxCoeff(), 4 * Tol<S>::step);

  // reset_momentum: the next step is plain SGD again.
  net.reset_momentum();
  const typename Net::WeightsV V2 = net.V();
  net.forward(x);
  net.loss_gradient(t, g1V, g1W);
  ASSERT_EQ(net.train(t, eta), Status::ok);
  EXPECT_LE((net.V() - (V2 - eta * g1V)).cwiseAbs().maxCoeff(), Tol<S>::step);
}

TYPED_TEST(SigmoidNetTraining, MomentumSpeedsUpSmallStepDescent) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  auto run = [](S beta) {
    TrainOptions<S> opts;
    opts.learning_rate = S(0.01);
    opts.momentum = beta;
    Net net(opts);
    net.initialize(5, S(0));
    const typename Net::Input x(S(0.5), S(-0.5), S(0.25), S(1));
    const typename Net::Output t(S(1), S(-1), S(0.5));
    for (int k = 0; k < 100; ++k) {
      net.forward(x);
      net.train(t);
    }
    net.forward(x);
    return net.loss(t);
  };
  EXPECT_LT(run(S(0.9)), S(0.5) * run(S(0)));
}

TYPED_TEST(SigmoidNetTraining, WeightDecayShrinksWeightsNotBiasesAtZeroGradient) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  TrainOptions<S> opts;
  opts.weight_decay = S(0.5);
  Net net(opts);
  net.initialize(8, S(0));
  const S eta = S(0.1);
  const typename Net::WeightsV V0 = net.V();
  const typename Net::WeightsW W0 = net.W();
  net.forward(Net::Input::Constant(S(0.4)));
  const typename Net::Output t = net.output();  // data gradient is exactly zero
  typename Net::WeightsV dV;
  typename Net::WeightsW dW;
  ASSERT_EQ(net.loss_gradient(t, dV, dW), Status::ok);
  EXPECT_EQ(dV.cwiseAbs().maxCoeff(), S(0));
  EXPECT_EQ(dW.cwiseAbs().maxCoeff(), S(0));
  ASSERT_EQ(net.train(t, eta), Status::ok);
  const S f = S(1) - eta * opts.weight_decay;
  EXPECT_TRUE(net.V().col(0) == V0.col(0));  // biases untouched
  EXPECT_TRUE(net.W().col(0) == W0.col(0));
  EXPECT_LE((net.V().template rightCols<4>() - f * V0.template rightCols<4>()).cwiseAbs().maxCoeff(),
            Tol<S>::step);
  EXPECT_LE((net.W().template rightCols<10>() - f * W0.template rightCols<10>()).cwiseAbs().maxCoeff(),
            Tol<S>::step);
  EXPECT_LT(net.W().template rightCols<10>().norm(), W0.template rightCols<10>().norm());

  // Zero output weights also give a zero data gradient for any target.
  Net net2(opts);
  net2.set_output_weights(Net::Output::Zero());
  const typename Net::WeightsV V2 = net2.V();
  net2.forward(Net::Input::Constant(S(0.4)));
  ASSERT_EQ(net2.train(Net::Output::Constant(S(5)), eta), Status::ok);
  EXPECT_LE((net2.V().template rightCols<4>() - f * V2.template rightCols<4>()).cwiseAbs().maxCoeff(),
            Tol<S>::step);
}

TYPED_TEST(SigmoidNetTraining, GradientClipLimitsStepNorm) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  TrainOptions<S> opts;
  opts.gradient_clip = S(0.01);
  Net net(opts);
  net.initialize(4, S(1));
  const typename Net::Input x(S(1), S(-1), S(0.5), S(2));
  const typename Net::Output t = Net::Output::Constant(S(10));  // large error
  const S eta = S(0.5);
  const typename Net::WeightsV V0 = net.V();
  const typename Net::WeightsW W0 = net.W();
  net.forward(x);
  typename Net::WeightsV dV;
  typename Net::WeightsW dW;
  net.loss_gradient(t, dV, dW);
  ASSERT_GT(std::sqrt(dV.squaredNorm() + dW.squaredNorm()), S(1));
  ASSERT_EQ(net.train(t, eta), Status::ok);
  EXPECT_TRUE(net.last_step_clipped());
  const S step = std::sqrt((net.V() - V0).squaredNorm() + (net.W() - W0).squaredNorm());
  EXPECT_NEAR(step, eta * opts.gradient_clip, S(1e-4) * eta * opts.gradient_clip);
  // Direction is the gradient's.
  const S cosine = -((net.W() - W0).cwiseProduct(dW).sum() + (net.V() - V0).cwiseProduct(dV).sum()) /
                   (step * std::sqrt(dV.squaredNorm() + dW.squaredNorm()));
  EXPECT_NEAR(cosine, S(1), S(1e-4));

  // Below the clip norm nothing is rescaled.
  net.forward(x);
  ASSERT_EQ(net.train(net.output(), eta), Status::ok);
  EXPECT_FALSE(net.last_step_clipped());

  // With weight decay the clipped step is −η·clip·g/‖g‖ for the full
  // gradient g = ∇L_data + λ·(weights, biases excluded).
  opts.weight_decay = S(0.3);
  Net dec(opts);
  dec.initialize(4, S(1));
  const typename Net::WeightsV D0 = dec.V();
  const typename Net::WeightsW E0 = dec.W();
  dec.forward(x);
  dec.loss_gradient(t, dV, dW);
  dV.template rightCols<4>() += opts.weight_decay * D0.template rightCols<4>();
  dW.template rightCols<10>() += opts.weight_decay * E0.template rightCols<10>();
  const S gnorm = std::sqrt(dV.squaredNorm() + dW.squaredNorm());
  ASSERT_EQ(dec.train(t, eta), Status::ok);
  EXPECT_TRUE(dec.last_step_clipped());
  const S f = eta * opts.gradient_clip / gnorm;
  EXPECT_LE((dec.V() - (D0 - f * dV)).cwiseAbs().maxCoeff(), Tol<S>::step);
  EXPECT_LE((dec.W() - (E0 - f * dW)).cwiseAbs().maxCoeff(), Tol<S>::step);
}

// ---- configuration ----

TYPED_TEST(SigmoidNetTraining, InvalidConfigurationThrows) {
  using S = TypeParam;
  using Lin = SigmoidNet<S, 4, 10, 3>;
  using Sc = SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  auto with = [](auto f) {
    TrainOptions<S> o;
    f(o);
    return o;
  };
  EXPECT_THROW(Lin(with([](auto& o) { o.learning_rate = 0; })), backstep::InvalidParameter);
  EXPECT_THROW(Lin(with([&](auto& o) { o.learning_rate = nan; })), backstep::InvalidParameter);
  EXPECT_THROW(Lin(with([](auto& o) { o.momentum = 1; })), backstep::InvalidParameter);
  EXPECT_THROW(Lin(with([](auto& o) { o.momentum = -0.1f; })), backstep::InvalidParameter);
  EXPECT_THROW(Lin(with([](auto& o) { o.weight_decay = -1; })), backstep::InvalidParameter);
  EXPECT_THROW(Lin(with([](auto& o) { o.gradient_clip = -1; })), backstep::InvalidParameter);
  try {
    Lin(with([](auto& o) { o.momentum = 1; }));
    ADD_FAILURE() << "no throw";
  } catch (const backstep::InvalidParameter& e) {
    EXPECT_EQ(e.key(), "momentum");
    EXPECT_NE(std::string(e.what()).find("[0, 1)"), std::string::npos) << e.what();
  }

  const auto lo = test_lo<S>();
  const auto hi = test_hi<S>();
  EXPECT_NO_THROW(Sc(lo, hi));
  EXPECT_THROW(Sc(hi, lo), backstep::InvalidParameter);
  EXPECT_THROW(Sc(lo, lo), backstep::InvalidParameter);
  auto bad = hi;
  bad(1) = nan;
  EXPECT_THROW(Sc(lo, bad), backstep::InvalidParameter);
  auto huge_lo = lo, huge_hi = hi;
  huge_lo(0) = -std::numeric_limits<S>::max();
  huge_hi(0) = std::numeric_limits<S>::max();  // hi - lo overflows
  EXPECT_THROW(Sc(huge_lo, huge_hi), backstep::InvalidParameter);

  // set_range validates as the constructor does, and a rejected range changes nothing.
  Sc ranged(lo, hi);
  EXPECT_THROW(ranged.set_range(hi, lo), backstep::InvalidParameter);
  EXPECT_THROW(ranged.set_range(lo, bad), backstep::InvalidParameter);
  EXPECT_TRUE(ranged.range_lo() == lo && ranged.range_hi() == hi);
  const typename Sc::Output lo2 = lo * S(2), hi2 = hi * S(2) + Sc::Output::Ones();
  ranged.set_range(lo2, hi2);
  EXPECT_TRUE(ranged.range_lo() == lo2 && ranged.range_hi() == hi2);
  EXPECT_FALSE(ranged.has_forward());
  ASSERT_EQ(ranged.forward(Sc::Input::Zero()), Status::ok);
  EXPECT_TRUE(((ranged.output() - lo2).array() > S(0)).all() && ((hi2 - ranged.output()).array() > S(0)).all());

  Lin net;
  const auto V0 = net.V();
  auto Vbad = V0;
  Vbad(2, 3) = std::numeric_limits<S>::infinity();
  EXPECT_THROW(net.set_V(Vbad), backstep::InvalidParameter);
  EXPECT_THROW(net.set_weights(Vbad, net.W()), backstep::InvalidParameter);
  auto Wbad = net.W();
  Wbad(0, 0) = nan;
  EXPECT_THROW(net.set_W(Wbad), backstep::InvalidParameter);
  EXPECT_TRUE(net.V() == V0);
  EXPECT_THROW(net.set_output_weights(typename Lin::Output(S(1), S(-1), S(1))), backstep::InvalidParameter);
  EXPECT_THROW(net.set_train_options(with([](auto& o) { o.momentum = 2; })),
               backstep::InvalidParameter);
  EXPECT_EQ(net.train_options().momentum, S(0));
}

// ---- initialisation ----

TEST(SigmoidNetInit, SplitMix64ReferenceStream) {
  // splitmix64 reference values for seed 0 (Vigna's splitmix64.c).
  backstep::detail::SplitMix64 g{0};
  EXPECT_EQ(g.next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(g.next(), 0x6E789E6AA1B965F4ull);
  EXPECT_EQ(g.next(), 0x06C45D188009454Full);
}

TYPED_TEST(SigmoidNetTraining, InitializeIsDeterministic) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 16, 3>;
  Net a, b, c;
  a.initialize(42, S(0));
  b.initialize(42, S(0));
  c.initialize(43, S(0));
  EXPECT_TRUE(bit_equal(a.V(), b.V()));
  EXPECT_TRUE(bit_equal(a.W(), b.W()));
  EXPECT_FALSE(a.V() == c.V());
  EXPECT_FALSE(a.W() == c.W());
  // Default construction is initialize(0, 0).
  Net d, e;
  e.initialize(0, S(0));
  EXPECT_TRUE(bit_equal(d.V(), e.V()));
  EXPECT_TRUE(bit_equal(d.W(), e.W()));
  // Xavier-like default bounds, and an explicit scale.
  EXPECT_LE(a.V().cwiseAbs().maxCoeff(), S(0.5));                  // 1/sqrt(4)
  EXPECT_LE(a.W().cwiseAbs().maxCoeff(), S(0.25));                 // 1/sqrt(16)
  EXPECT_GT(a.V().cwiseAbs().maxCoeff(), S(0.3));
  a.initialize(42, S(2));
  EXPECT_LE(a.V().cwiseAbs().maxCoeff(), S(2));
  EXPECT_GT(a.V().cwiseAbs().maxCoeff(), S(1));
  EXPECT_TRUE(bit_equal(a.V(), (S(4) * b.V()).eval()));  // power-of-two scale ratio
  // Same stream for float and double.
  SigmoidNet<double, 4, 16, 3> dd;
  dd.initialize(42, 0.0);
  EXPECT_TRUE(b.V() == dd.V().template cast<S>());
  EXPECT_TRUE(b.W() == dd.W().template cast<S>());
  // Non-positive or non-finite scale means the default.
  c.initialize(42, S(-1));
  EXPECT_TRUE(bit_equal(c.V(), b.V()));
  c.initialize(42, std::numeric_limits<S>::quiet_NaN());
  EXPECT_TRUE(bit_equal(c.V(), b.V()));
}

}  // namespace
