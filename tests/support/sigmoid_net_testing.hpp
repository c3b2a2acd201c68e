// Shared helpers of the SigmoidNet tests (test_sigmoid_net*.cpp): seeded
// test-side random numbers, nets of either output kind, the same net in
// double, central finite differences and tolerances per scalar.
#pragma once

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


namespace sigmoid_net_testing {

using backstep::OutputKind;
using backstep::SigmoidNet;
using backstep::Status;
using backstep::TrainOptions;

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
inline double rel_error(const A& analytic, const B& reference) {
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


using Scalars = ::testing::Types<double, float>;

}  // namespace sigmoid_net_testing
