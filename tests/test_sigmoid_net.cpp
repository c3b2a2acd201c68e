// Tests for backstep/sigmoid_net.hpp: analytic Jacobian and weight gradient
// against central finite differences, training behaviour, deterministic
// initialisation, text round trip and rejection of malformed text, fault
// handling, and absence of heap allocation in the real-time steps.
#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif

#include <cstdio>
#include <cstdlib>

// Eigen's malloc guard (and every other Eigen check) reports through
// eigen_assert, which is compiled out under NDEBUG. Keep it active in this
// test regardless of the build type.
namespace sigmoid_net_test {
[[noreturn]] inline void eigen_assert_failed(const char* cond, const char* file, int line) {
  std::fprintf(stderr, "eigen_assert failed: %s at %s:%d\n", cond, file, line);
  std::abort();
}
}  // namespace sigmoid_net_test
#ifndef eigen_assert
#define eigen_assert(x) \
  do { \
    if (!(x)) ::sigmoid_net_test::eigen_assert_failed(#x, __FILE__, __LINE__); \
  } while (false)
#endif

#include "backstep/sigmoid_net.hpp"
#include "support/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <vector>


namespace {

using backstep::OutputKind;
using backstep::SigmoidNet;
using backstep::Status;
using backstep::TrainOptions;

// ---- helpers ----

/// Test-side random numbers (splitmix64, same on every platform).
struct Rng {
  backstep::detail::SplitMix64 g;
  explicit Rng(std::uint64_t seed) : g{seed} {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * 0.5 * (g.symmetric() + 1.0); }
  template <class V>
  V vector(double lo, double hi) {
    V v;
    for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = typename V::Scalar(uniform(lo, hi));
    return v;
  }
};

template <class S>
Eigen::Matrix<S, 3, 1> test_lo() {
  return Eigen::Matrix<S, 3, 1>(S(-1), S(-2), S(0));
}
template <class S>
Eigen::Matrix<S, 3, 1> test_hi() {
  return Eigen::Matrix<S, 3, 1>(S(1), S(3), S(0.5));
}

/// A net of the given type; scaled_sigmoid nets get the range test_lo..test_hi.
template <class Net>
Net make_net(const TrainOptions<typename Net::Output::Scalar>& opts = {}) {
  using S = typename Net::Output::Scalar;
  if constexpr (Net::kKind == OutputKind::scaled_sigmoid) {
    return Net(test_lo<S>(), test_hi<S>(), opts);
  } else {
    return Net(opts);
  }
}

/// The same network in double (weights and range converted exactly).
template <class S, int I, int H, int O, OutputKind K>
SigmoidNet<double, I, H, O, K> to_double(const SigmoidNet<S, I, H, O, K>& n) {
  using D = SigmoidNet<double, I, H, O, K>;
  D d = [&] {
    if constexpr (K == OutputKind::scaled_sigmoid) {
      return D(n.range_lo().template cast<double>(), n.range_hi().template cast<double>());
    } else {
      return D();
    }
  }();
  d.set_weights(n.V().template cast<double>(), n.W().template cast<double>());
  d.set_output_weights(n.output_weights().template cast<double>());
  return d;
}

/// Central finite-difference input Jacobian of a double net.
template <class NetD>
Eigen::Matrix<double, NetD::kOutputs, NetD::kInputs> fd_jacobian(NetD& net,
                                                                 const typename NetD::Input& x) {
  Eigen::Matrix<double, NetD::kOutputs, NetD::kInputs> J;
  const double h = 1e-5;
  for (int i = 0; i < NetD::kInputs; ++i) {
    typename NetD::Input xp = x, xm = x;
    xp(i) += h;
    xm(i) -= h;
    net.forward(xp);
    const typename NetD::Output yp = net.output();
    net.forward(xm);
    const typename NetD::Output ym = net.output();
    J.col(i) = (yp - ym) / (2 * h);
  }
  net.forward(x);
  return J;
}

template <class A, class B>
double rel_error(const A& analytic, const B& reference) {
  const double scale = std::max(reference.norm(), 1e-3);
  return (analytic.template cast<double>() - reference).norm() / scale;
}

template <class M>
bool bit_equal(const M& a, const M& b) {
  return std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * std::size_t(a.size())) == 0;
}

template <class S>
struct Tol;
template <>
struct Tol<double> {
  static constexpr double jacobian = 1e-6;  // vs central FD in double
  static constexpr double gradient = 1e-6;
  static constexpr double step = 1e-12;
};
template <>
struct Tol<float> {
  // float analytic vs double FD of the same (exactly converted) weights:
  // limited by float rounding of the forward/backward sums.
  static constexpr double jacobian = 1e-5;
  static constexpr double gradient = 1e-5;
  static constexpr double step = 2e-6;
};

template <class T>
class SigmoidNetTest : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(SigmoidNetTest, Scalars);

// ---- Jacobian against finite differences ----

template <class S, int H, OutputKind K>
double max_jacobian_error() {
  using Net = SigmoidNet<S, 4, H, 3, K>;
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Net net = make_net<Net>();
    net.initialize(seed, seed % 2 ? S(0) : S(1.5));  // Xavier and a saturating scale
    auto ref = to_double(net);
    Rng rng(100 + seed);
    for (int k = 0; k < 40; ++k) {
      const auto x = rng.vector<typename Net::Input>(-2.0, 2.0);
      EXPECT_EQ(net.forward(x), Status::ok);
      typename Net::Jacobian J;
      EXPECT_EQ(net.jacobian(J), Status::ok);
      const auto Jfd = fd_jacobian(ref, x.template cast<double>());
      worst = std::max(worst, rel_error(J, Jfd));

      // Selected columns match the full Jacobian exactly.
      typename Net::template JacobianColumns<2> J01;
      typename Net::template JacobianColumns<2> J23;
      typename Net::template JacobianColumns<1> J3;
      EXPECT_EQ((net.template jacobian_columns<0, 2>(J01)), Status::ok);
      EXPECT_EQ((net.template jacobian_columns<2, 2>(J23)), Status::ok);
      EXPECT_EQ((net.template jacobian_columns<3, 1>(J3)), Status::ok);
      EXPECT_LE((J01 - J.template leftCols<2>()).cwiseAbs().maxCoeff(),
                4 * std::numeric_limits<S>::epsilon() * (1 + J.cwiseAbs().maxCoeff()));
      EXPECT_LE((J23 - J.template middleCols<2>(2)).cwiseAbs().maxCoeff(),
                4 * std::numeric_limits<S>::epsilon() * (1 + J.cwiseAbs().maxCoeff()));
      EXPECT_LE((J3 - J.template rightCols<1>()).cwiseAbs().maxCoeff(),
                4 * std::numeric_limits<S>::epsilon() * (1 + J.cwiseAbs().maxCoeff()));
    }
  }
  return worst;
}

TYPED_TEST(SigmoidNetTest, JacobianMatchesFiniteDifferences) {
  using S = TypeParam;
  const double tol = Tol<S>::jacobian;
  const double e[6] = {
      max_jacobian_error<S, 10, OutputKind::linear>(),
      max_jacobian_error<S, 16, OutputKind::linear>(),
      max_jacobian_error<S, 32, OutputKind::linear>(),
      max_jacobian_error<S, 10, OutputKind::scaled_sigmoid>(),
      max_jacobian_error<S, 16, OutputKind::scaled_sigmoid>(),
      max_jacobian_error<S, 32, OutputKind::scaled_sigmoid>(),
  };
  const char* names[6] = {"4-10-3 linear", "4-16-3 linear", "4-32-3 linear",
                          "4-10-3 scaled", "4-16-3 scaled", "4-32-3 scaled"};
  for (int i = 0; i < 6; ++i) {
    EXPECT_LE(e[i], tol) << names[i];
    std::printf("  [jacobian %s %s] max relative error %.3g (tol %.0e)\n",
                sizeof(S) == 8 ? "double" : "float ", names[i], e[i], tol);
  }
}

// ---- weight gradient against finite differences ----

template <class Net>
double max_gradient_error_fd(std::uint64_t seed) {
  // Double only: central FD of the loss for every weight and bias.
  Net net = make_net<Net>();
  net.initialize(seed, seed % 2 ? 0.0 : 1.2);
  net.set_output_weights(typename Net::Output(1.0, 0.5, 2.0));
  Rng rng(seed * 7 + 3);
  const auto x = rng.vector<typename Net::Input>(-2.0, 2.0);
  const auto t = rng.vector<typename Net::Output>(-1.0, 1.0);
  net.forward(x);
  typename Net::WeightsV dV;
  typename Net::WeightsW dW;
  EXPECT_EQ(net.loss_gradient(t, dV, dW), Status::ok);

  const double h = 1e-6;
  auto loss_at = [&](const typename Net::WeightsV& V, const typename Net::WeightsW& W) {
    net.set_weights(V, W);
    net.forward(x);
    return net.loss(t);
  };
  const typename Net::WeightsV V0 = net.V();
  const typename Net::WeightsW W0 = net.W();
  typename Net::WeightsV fdV;
  typename Net::WeightsW fdW;
  for (int r = 0; r < V0.rows(); ++r)
    for (int c = 0; c < V0.cols(); ++c) {
      typename Net::WeightsV Vp = V0, Vm = V0;
      Vp(r, c) += h;
      Vm(r, c) -= h;
      fdV(r, c) = (loss_at(Vp, W0) - loss_at(Vm, W0)) / (2 * h);
    }
  for (int r = 0; r < W0.rows(); ++r)
    for (int c = 0; c < W0.cols(); ++c) {
      typename Net::WeightsW Wp = W0, Wm = W0;
      Wp(r, c) += h;
      Wm(r, c) -= h;
      fdW(r, c) = (loss_at(V0, Wp) - loss_at(V0, Wm)) / (2 * h);
    }
  const double scale =
      std::max({dV.cwiseAbs().maxCoeff(), dW.cwiseAbs().maxCoeff(), 1e-3});
  return std::max((dV - fdV).cwiseAbs().maxCoeff(), (dW - fdW).cwiseAbs().maxCoeff()) / scale;
}

TEST(SigmoidNetGradient, LossGradientMatchesFiniteDifferencesDouble) {
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    worst = std::max(worst, max_gradient_error_fd<SigmoidNet<double, 4, 10, 3>>(seed));
    worst = std::max(worst, max_gradient_error_fd<SigmoidNet<double, 4, 16, 3>>(seed));
    worst = std::max(worst, max_gradient_error_fd<SigmoidNet<double, 4, 32, 3>>(seed));
    worst = std::max(
        worst,
        max_gradient_error_fd<SigmoidNet<double, 4, 10, 3, OutputKind::scaled_sigmoid>>(seed));
    worst = std::max(
        worst,
        max_gradient_error_fd<SigmoidNet<double, 4, 32, 3, OutputKind::scaled_sigmoid>>(seed));
  }
  EXPECT_LE(worst, 1e-6);
  std::printf("  [gradient double vs FD] max error / max|g| %.3g (tol 1e-6)\n", worst);
}

template <class S, OutputKind K>
double max_gradient_error_vs_double() {
  using Net = SigmoidNet<S, 4, 16, 3, K>;
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Net net = make_net<Net>();
    net.initialize(seed, S(0));
    net.set_output_weights(typename Net::Output(S(1), S(0.5), S(2)));
    auto ref = to_double(net);
    Rng rng(seed);
    const auto x = rng.vector<typename Net::Input>(-2.0, 2.0);
    const auto t = rng.vector<typename Net::Output>(-1.0, 1.0);
    net.forward(x);
    ref.forward(x.template cast<double>());
    typename Net::WeightsV dV;
    typename Net::WeightsW dW;
    typename decltype(ref)::WeightsV rV;
    typename decltype(ref)::WeightsW rW;
    EXPECT_EQ(net.loss_gradient(t, dV, dW), Status::ok);
    EXPECT_EQ(ref.loss_gradient(t.template cast<double>(), rV, rW), Status::ok);
    const double scale = std::max({rV.cwiseAbs().maxCoeff(), rW.cwiseAbs().maxCoeff(), 1e-3});
    worst = std::max(worst, std::max((dV.template cast<double>() - rV).cwiseAbs().maxCoeff(),
                                     (dW.template cast<double>() - rW).cwiseAbs().maxCoeff()) /
                                scale);
  }
  return worst;
}

TYPED_TEST(SigmoidNetTest, LossGradientMatchesDoubleReference) {
  using S = TypeParam;
  const double e1 = max_gradient_error_vs_double<S, OutputKind::linear>();
  const double e2 = max_gradient_error_vs_double<S, OutputKind::scaled_sigmoid>();
  EXPECT_LE(e1, Tol<S>::gradient);
  EXPECT_LE(e2, Tol<S>::gradient);
}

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

TYPED_TEST(SigmoidNetTest, TrainReducesLossOnFixedSample) {
  using S = TypeParam;
  check_train_reduces_loss<SigmoidNet<S, 4, 10, 3>>();
  check_train_reduces_loss<SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>>();
}

TYPED_TEST(SigmoidNetTest, TrainWithoutValidForwardFaults) {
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

TYPED_TEST(SigmoidNetTest, LearnsTeacherNetwork) {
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

TYPED_TEST(SigmoidNetTest, MomentumFollowsHeavyBallRecursion) {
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

TYPED_TEST(SigmoidNetTest, MomentumSpeedsUpSmallStepDescent) {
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

TYPED_TEST(SigmoidNetTest, WeightDecayShrinksWeightsNotBiasesAtZeroGradient) {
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

TYPED_TEST(SigmoidNetTest, GradientClipLimitsStepNorm) {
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

TYPED_TEST(SigmoidNetTest, InvalidConfigurationThrows) {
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

TYPED_TEST(SigmoidNetTest, InitializeIsDeterministic) {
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

// ---- text format ----

TYPED_TEST(SigmoidNetTest, TextRoundTripIsBitExact) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  Net a;
  a.initialize(77, S(3));
  auto V = a.V();
  V(0, 0) = std::numeric_limits<S>::denorm_min();
  V(1, 1) = -std::numeric_limits<S>::max();
  V(2, 2) = S(-0.0);
  V(3, 3) = S(1) / S(3);
  V(4, 4) = std::numeric_limits<S>::min();
  V(5, 0) = S(0.1);
  a.set_V(V);
  const std::string text = a.to_text();
  EXPECT_EQ(text.rfind("backstep-sigmoidnet 1\n4 10 3 linear\nV\n", 0), 0u) << text;

  Net b;
  b.initialize(1, S(1));
  std::string err;
  ASSERT_TRUE(b.from_text(text, &err)) << err;
  EXPECT_TRUE(bit_equal(a.V(), b.V()));
  EXPECT_TRUE(bit_equal(a.W(), b.W()));
  EXPECT_TRUE(std::signbit(b.V()(2, 2)));
  EXPECT_EQ(b.to_text(), text);

  // CRLF line endings, extra spaces and trailing blank lines are accepted.
  std::string crlf;
  for (char ch : text) {
    if (ch == '\n') crlf += "  \r\n";
    else if (ch == ' ') crlf += " \t ";
    else crlf += ch;
  }
  crlf += "\r\n\n";
  Net c;
  ASSERT_TRUE(c.from_text(crlf, &err)) << err;
  EXPECT_TRUE(bit_equal(a.V(), c.V()));
  EXPECT_TRUE(bit_equal(a.W(), c.W()));

  // A loaded net computes what the original computes.
  const typename Net::Input x(S(0.1), S(0.2), S(0.3), S(0.4));
  Net e;
  e.initialize(77, S(3));
  Net f;
  ASSERT_TRUE(f.from_text(e.to_text(), &err)) << err;
  e.forward(x);
  f.forward(x);
  EXPECT_TRUE(bit_equal(e.output(), f.output()));
}

TYPED_TEST(SigmoidNetTest, TextRoundTripScaledSigmoidKeepsRange) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>;
  typename Net::Output lo(S(0.1), S(-3.3), S(1e-7));
  typename Net::Output hi(S(0.8), S(2.7), S(0.3));
  Net a(lo, hi);
  a.initialize(5, S(0));
  const std::string text = a.to_text();
  EXPECT_EQ(text.rfind("backstep-sigmoidnet 1\n4 10 3 scaled_sigmoid\nrange ", 0), 0u) << text;
  Net b(test_lo<S>(), test_hi<S>());
  std::string err;
  ASSERT_TRUE(b.from_text(text, &err)) << err;
  EXPECT_TRUE(bit_equal(b.range_lo(), lo));
  EXPECT_TRUE(bit_equal(b.range_hi(), hi));
  EXPECT_TRUE(bit_equal(a.V(), b.V()));
  EXPECT_TRUE(bit_equal(a.W(), b.W()));
  EXPECT_EQ(b.to_text(), text);
  const typename Net::Input x(S(0.1), S(-0.2), S(0.3), S(0.4));
  a.forward(x);
  b.forward(x);
  EXPECT_TRUE(bit_equal(a.output(), b.output()));
}

/// Replace the first occurrence of `from` in `s` by `to`.
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

/// Text with its n-th line (1-based) replaced.
std::string with_line(const std::string& text, int n, const std::string& line) {
  std::string out;
  int k = 1;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t e = text.find('\n', pos);
    if (e == std::string::npos) e = text.size();
    out += (k == n ? line : text.substr(pos, e - pos)) + "\n";
    pos = e + 1;
    ++k;
  }
  return out;
}

TYPED_TEST(SigmoidNetTest, MalformedTextIsRejectedWithMessage) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  using Scaled = SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>;
  Net src;
  src.initialize(9, S(0));
  const std::string good = src.to_text();
  // Lines: 1 header, 2 sizes, 3 "V", 4..13 V rows, 14 "W", 15..17 W rows.
  const std::string huge = sizeof(S) == 8 ? "1e999" : "1e39";

  struct Case {
    std::string name, text, expect;
  };
  const Case cases[] = {
      {"empty", "", "got end of text"},
      {"wrong magic", replaced(good, "backstep-sigmoidnet", "backstep-net"),
       "line 1 (header): expected 'backstep-sigmoidnet 1'"},
      {"wrong version", replaced(good, "backstep-sigmoidnet 1", "backstep-sigmoidnet 2"),
       "unsupported version"},
      {"wrong hidden size", replaced(good, "4 10 3 linear", "4 8 3 linear"),
       "expected '4 10 3 linear', got '4 8 3 linear'"},
      {"wrong input size", replaced(good, "4 10 3 linear", "5 10 3 linear"),
       "expected '4 10 3 linear'"},
      {"wrong kind", replaced(good, "4 10 3 linear", "4 10 3 scaled_sigmoid"),
       "expected '4 10 3 linear'"},
      {"missing V label", with_line(good, 3, "X"), "line 3 (V label): expected 'V'"},
      {"short V row", with_line(good, 5, "1 2 3 4"),
       "line 5 (V row 2 of 10, 5 numbers): expected 5 numbers, got 4"},
      {"long V row", with_line(good, 5, "1 2 3 4 5 6"), "expected 5 numbers, got more"},
      {"not a number", with_line(good, 6, "1 2 abc 4 5"), "number 3 'abc' is not a number"},
      {"trailing junk on number", with_line(good, 6, "1 2 3.5x 4 5"), "'3.5x' is not a number"},
      {"nan", with_line(good, 7, "1 nan 3 4 5"), "'nan' is not finite"},
      {"inf", with_line(good, 15, "inf 0 0 0 0 0 0 0 0 0 0"), "line 15 (W row 1 of 3"},
      {"overflow", with_line(good, 8, "1 2 3 4 " + huge), "'" + huge + "' is not finite"},
      {"truncated W", good.substr(0, good.rfind("\n", good.size() - 2) + 1),
       "line 17: expected W row 3 of 3, 11 numbers, got end of text (truncated)"},
      {"truncated mid-row", good.substr(0, good.size() - 10), "line 17 (W row 3 of 3"},
      {"truncated in last number", good.substr(0, good.size() - 2),
       "line 17 (W row 3 of 3, 11 numbers): missing end of line (text truncated?)"},
      {"missing final newline", good.substr(0, good.size() - 1), "missing end of line"},
      {"truncated after V", good.substr(0, good.find("W\n")), "expected 'W', got end of text"},
      {"trailing content", good + "extra\n", "line 18 (end): expected end of text"},
  };
  for (const Case& c : cases) {
    Net net;
    net.initialize(1, S(0));
    const auto V0 = net.V();
    const auto W0 = net.W();
    std::string err;
    EXPECT_FALSE(net.from_text(c.text, &err)) << c.name;
    EXPECT_NE(err.find(c.expect), std::string::npos)
        << c.name << ": message was '" << err << "', expected to contain '" << c.expect << "'";
    EXPECT_TRUE(bit_equal(net.V(), V0)) << c.name;
    EXPECT_TRUE(bit_equal(net.W(), W0)) << c.name;
    EXPECT_FALSE(net.from_text(c.text)) << c.name;  // error pointer is optional
  }

  // Scaled-sigmoid specific problems.
  Scaled ssrc(test_lo<S>(), test_hi<S>());
  const std::string sgood = ssrc.to_text();
  const Case scases[] = {
      {"linear text into scaled net", good, "expected '4 10 3 scaled_sigmoid'"},
      {"missing range", with_line(sgood, 3, "V"), "line 3 (range): expected 'range' followed by 6"},
      {"short range", with_line(sgood, 3, "range 0 1 0 1 0"), "expected 6 numbers, got 5"},
      {"lo >= hi", with_line(sgood, 3, "range 0 1 2 1 0 1"), "range.hi = 1: expected a value > range.lo"},
      {"nan range", with_line(sgood, 3, "range 0 1 nan 1 0 1"), "'nan' is not finite"},
  };
  for (const Case& c : scases) {
    Scaled net(test_lo<S>(), test_hi<S>());
    const auto V0 = net.V();
    std::string err;
    EXPECT_FALSE(net.from_text(c.text, &err)) << c.name;
    EXPECT_NE(err.find(c.expect), std::string::npos)
        << c.name << ": message was '" << err << "', expected to contain '" << c.expect << "'";
    EXPECT_TRUE(bit_equal(net.V(), V0)) << c.name;
    EXPECT_TRUE(bit_equal(net.range_lo(), test_lo<S>())) << c.name;
    EXPECT_TRUE(bit_equal(net.range_hi(), test_hi<S>())) << c.name;
  }
  std::string err;
  Net net;
  net.from_text(replaced(good, "4 10 3 linear", "4 8 3 linear"), &err);
  std::printf("  [example message] %s\n", err.c_str());
}

// ---- faults ----

TYPED_TEST(SigmoidNetTest, NonFiniteInputsFaultAndLeaveWeightsUnchanged) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3, OutputKind::scaled_sigmoid>;
  Net net(test_lo<S>(), test_hi<S>());
  net.initialize(6, S(0));
  const auto V0 = net.V();
  const auto W0 = net.W();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();

  typename Net::Input x(S(0.1), nan, S(0.3), S(0.4));
  EXPECT_EQ(net.forward(x), Status::fault_invalid_input);
  EXPECT_TRUE(backstep::all_finite(net.output()));
  EXPECT_TRUE(net.output().isZero(0));
  typename Net::Jacobian J = Net::Jacobian::Constant(S(7));
  EXPECT_EQ(net.jacobian(J), Status::fault_invalid_input);
  EXPECT_TRUE(J.isZero(0));
  EXPECT_EQ(net.train(Net::Output::Zero()), Status::fault_invalid_input);
  x(1) = inf;
  EXPECT_EQ(net.forward(x), Status::fault_invalid_input);

  x(1) = S(0.2);
  ASSERT_EQ(net.forward(x), Status::ok);
  EXPECT_EQ(net.train(typename Net::Output(S(0), nan, S(0))), Status::fault_invalid_input);
  EXPECT_EQ(net.train(typename Net::Output(inf, S(0), S(0))), Status::fault_invalid_input);
  EXPECT_TRUE(std::isnan(net.loss(typename Net::Output(S(0), nan, S(0)))));
  typename Net::WeightsV dV;
  typename Net::WeightsW dW;
  EXPECT_EQ(net.loss_gradient(typename Net::Output(S(0), nan, S(0)), dV, dW),
            Status::fault_invalid_input);
  EXPECT_TRUE(dV.isZero(0) && dW.isZero(0));
  EXPECT_EQ(net.train(Net::Output::Zero(), nan), Status::fault_invalid_input);
  EXPECT_EQ(net.train(Net::Output::Zero(), -inf), Status::fault_invalid_input);
  EXPECT_EQ(net.train(Net::Output::Zero(), S(-1)), Status::fault_invalid_input);
  EXPECT_TRUE(bit_equal(net.V(), V0));
  EXPECT_TRUE(bit_equal(net.W(), W0));
  EXPECT_TRUE(net.has_forward());  // the faulted train calls kept the activations
  EXPECT_TRUE(backstep::all_finite(net.output()));
}

TYPED_TEST(SigmoidNetTest, OverflowingStepFaultsAndLeavesWeightsUnchanged) {
  using S = TypeParam;
  using Net = SigmoidNet<S, 4, 10, 3>;
  TrainOptions<S> opts;
  opts.momentum = S(0.5);
  Net net(opts);
  net.initialize(6, S(1));
  const typename Net::Input x(S(1), S(2), S(-1), S(0.5));
  // A finite target and a finite learning rate whose product overflows.
  const typename Net::Output t = Net::Output::Constant(std::numeric_limits<S>::max() / S(4));
  net.forward(x);
  const auto V0 = net.V();
  const auto W0 = net.W();
  EXPECT_EQ(net.train(t, std::numeric_limits<S>::max()), Status::fault_invalid_input);
  EXPECT_TRUE(bit_equal(net.V(), V0));
  EXPECT_TRUE(bit_equal(net.W(), W0));
  // Momentum state unchanged too: the next ordinary step is plain SGD.
  typename Net::WeightsV gV;
  typename Net::WeightsW gW;
  const typename Net::Output t2 = Net::Output::Constant(S(0.5));
  net.loss_gradient(t2, gV, gW);
  ASSERT_EQ(net.train(t2, S(0.1)), Status::ok);
  EXPECT_LE((net.V() - (V0 - S(0.1) * gV)).cwiseAbs().maxCoeff(), Tol<S>::step);
  EXPECT_TRUE(backstep::all_finite(net.V()) && backstep::all_finite(net.W()));
}

TYPED_TEST(SigmoidNetTest, ExtremeInputsStayFinite) {
  using S = TypeParam;
  SigmoidNet<S, 4, 32, 3, OutputKind::scaled_sigmoid> net(test_lo<S>(), test_hi<S>());
  net.initialize(2, S(3));
  const S big = std::numeric_limits<S>::max() / S(8);
  using In = typename decltype(net)::Input;
  // Large inputs saturate the hidden layer; absurd ones (V x̄ overflowing to
  // inf − inf) fault. Either way the output is finite and inside the range.
  int ok = 0;
  for (const In& x : {In(big, -big, big, -big), In(-big, -big, -big, -big), In(S(1e4), 0, 0, 0),
                      In(S(-1e30), S(1e30), 0, 0)}) {
    const Status st = net.forward(x);
    EXPECT_TRUE(backstep::all_finite(net.output()));
    typename decltype(net)::Jacobian J;
    if (st == Status::ok) {
      ++ok;
      EXPECT_TRUE((net.output().array() >= test_lo<S>().array()).all());
      EXPECT_TRUE((net.output().array() <= test_hi<S>().array()).all());
      ASSERT_EQ(net.jacobian(J), Status::ok);
      EXPECT_TRUE(backstep::all_finite(J));
    } else {
      EXPECT_EQ(st, Status::fault_invalid_input);
      EXPECT_TRUE(net.output().isZero(0));
      EXPECT_EQ(net.jacobian(J), Status::fault_invalid_input);
    }
  }
  EXPECT_GE(ok, 2);
}

// ---- real-time safety ----

static_assert(noexcept(std::declval<SigmoidNet<double, 4, 10, 3>&>().forward(
    std::declval<const Eigen::Vector4d&>())));
static_assert(noexcept(std::declval<SigmoidNet<double, 4, 10, 3>&>().train(
    std::declval<const Eigen::Vector3d&>(), 0.1)));
static_assert(noexcept(std::declval<const SigmoidNet<double, 4, 10, 3>&>().jacobian(
    std::declval<Eigen::Matrix<double, 3, 4>&>())));

TEST(SigmoidNetNoAlloc, GuardsAreLive) {
  // The counting operator new sees allocations ...
  const long before = backstep::test::allocation_count();
  // (a call of the function itself: a new-expression's pair may be elided)
  void* p = ::operator new(sizeof(int));
  ::operator delete(p);
  const std::vector<double> buffer(16);
  EXPECT_EQ(backstep::test::allocation_count() - before, 2);
  // ... and Eigen's guard aborts on a heap allocation.
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXd v(16);
        v.setZero();
        std::printf("%g\n", v.sum());
      },
      "");
}

template <class Net>
void run_steps_without_allocation() {
  using S = typename Net::Output::Scalar;
  TrainOptions<S> opts;
  opts.learning_rate = S(0.01);
  opts.momentum = S(0.9);
  opts.weight_decay = S(1e-4);
  opts.gradient_clip = S(1);
  Net net = make_net<Net>(opts);
  net.initialize(1, S(0));
  Rng rng(3);
  typename Net::Input xs[64];
  typename Net::Output ts[64];
  for (int k = 0; k < 64; ++k) {
    xs[k] = rng.vector<typename Net::Input>(-1.0, 1.0);
    ts[k] = rng.vector<typename Net::Output>(0.0, 0.4);
  }
  typename Net::Input bad = xs[0];
  bad(2) = std::numeric_limits<S>::quiet_NaN();
  typename Net::Jacobian J;
  typename Net::template JacobianColumns<2> J2;
  typename Net::WeightsV dV;
  typename Net::WeightsW dW;
  int faults = 0;
  S sink = 0;

  const long before = backstep::test::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 1000; ++k) {
    const auto& x = xs[k % 64];
    const auto& t = ts[k % 64];
    faults += is_fault(net.forward(x));
    faults += is_fault(net.jacobian(J));
    faults += is_fault(net.template jacobian_columns<0, 2>(J2));
    faults += is_fault(net.loss_gradient(t, dV, dW));
    sink += net.loss(t) + J(0, 0) + J2(1, 1);
    faults += is_fault(net.train(t));
    // Fault paths as well.
    faults -= is_fault(net.forward(bad));
    faults -= is_fault(net.train(t));
  }
  Eigen::internal::set_is_malloc_allowed(true);
  const long allocations = backstep::test::allocation_count() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(faults, -2000);
  EXPECT_TRUE(std::isfinite(sink));
}

TYPED_TEST(SigmoidNetTest, RealTimeStepsDoNotAllocate) {
  using S = TypeParam;
  run_steps_without_allocation<SigmoidNet<S, 4, 10, 3>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 16, 3>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 32, 3>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 32, 3, OutputKind::scaled_sigmoid>>();
  run_steps_without_allocation<SigmoidNet<S, 4, 16, 3, OutputKind::scaled_sigmoid>>();
}

// ---- unusual sizes (storage-order corner cases: 1-wide layers) ----

template <class Net>
void check_small_net(Net net) {
  using S = typename Net::Output::Scalar;
  net.initialize(21, S(1));
  Rng rng(4);
  const auto x = rng.vector<typename Net::Input>(-1.0, 1.0);
  ASSERT_EQ(net.forward(x), Status::ok);
  typename Net::Jacobian J;
  ASSERT_EQ(net.jacobian(J), Status::ok);
  auto ref = to_double(net);
  EXPECT_LE(rel_error(J, fd_jacobian(ref, x.template cast<double>())), Tol<S>::jacobian);
  typename Net::template JacobianColumns<1> J0;
  ASSERT_EQ((net.template jacobian_columns<0, 1>(J0)), Status::ok);
  EXPECT_TRUE(J0.isApprox(J.template leftCols<1>()));
  const typename Net::Output t = net.output() * S(0.9);
  const S l0 = net.loss(t);
  ASSERT_EQ(net.train(t, S(0.05)), Status::ok);
  net.forward(x);
  EXPECT_LT(net.loss(t), l0);
  Net copy = net;
  copy.initialize(1, S(0));
  std::string err;
  ASSERT_TRUE(copy.from_text(net.to_text(), &err)) << err;
  EXPECT_TRUE(bit_equal(copy.V(), net.V()));
  EXPECT_TRUE(bit_equal(copy.W(), net.W()));
}

TEST(SigmoidNetSizes, OneWideLayersWork) {
  check_small_net(SigmoidNet<double, 1, 1, 1>());
  check_small_net(SigmoidNet<double, 3, 5, 1>());
  check_small_net(SigmoidNet<float, 1, 3, 2>());
  using Wide = SigmoidNet<double, 2, 1, 4, OutputKind::scaled_sigmoid>;
  check_small_net(Wide(Wide::Output::Constant(-1), Wide::Output::Constant(1)));
  using One = SigmoidNet<float, 1, 1, 1, OutputKind::scaled_sigmoid>;
  check_small_net(One(One::Output::Constant(-2.f), One::Output::Constant(3.f)));
}

// ---- normalisation helper ----

TYPED_TEST(SigmoidNetTest, AffineMapMapsRangeToUnitInterval) {
  using S = TypeParam;
  using Map = backstep::AffineMap<S, 4>;
  const typename Map::Vector lo(S(-1), S(0), S(2), S(-10));
  const typename Map::Vector hi(S(1), S(4), S(3), S(10));
  const Map m = Map::from_range(lo, hi);
  EXPECT_LE((m.apply(lo) + Map::Vector::Ones()).cwiseAbs().maxCoeff(), S(1e-6));
  EXPECT_LE((m.apply(hi) - Map::Vector::Ones()).cwiseAbs().maxCoeff(), S(1e-6));
  const typename Map::Vector x(S(0.3), S(1), S(2.5), S(-7));
  EXPECT_LE((m.invert(m.apply(x)) - x).cwiseAbs().maxCoeff(), S(1e-5));
  const Map id;
  EXPECT_TRUE(id.apply(x) == x);
}

}  // namespace
