// SigmoidNet's analytic derivatives (backstep/sigmoid_net.hpp): the input
// Jacobian and the weight gradient against central finite differences, for
// 4-10-3, 4-16-3 and 4-32-3 nets of both output kinds, in double and float.
// (Training: test_sigmoid_net_training.cpp; text format: test_sigmoid_net_text.cpp.)

#include "support/sigmoid_net_testing.hpp"

namespace {

using namespace sigmoid_net_testing;

template <class T>
class SigmoidNetDerivatives : public ::testing::Test {};
TYPED_TEST_SUITE(SigmoidNetDerivatives, Scalars);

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

TYPED_TEST(SigmoidNetDerivatives, JacobianMatchesFiniteDifferences) {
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

TYPED_TEST(SigmoidNetDerivatives, LossGradientMatchesDoubleReference) {
  using S = TypeParam;
  const double e1 = max_gradient_error_vs_double<S, OutputKind::linear>();
  const double e2 = max_gradient_error_vs_double<S, OutputKind::scaled_sigmoid>();
  EXPECT_LE(e1, Tol<S>::gradient);
  EXPECT_LE(e2, Tol<S>::gradient);
}

}  // namespace
