// detail::exp_negated, the sigmoid's exponential: accuracy in ulp against a
// long-double exp, every block length (the odd tail), the special values
// std::exp gives, and the documented flush to zero below e^−708.05.
#include "test_support.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "backstep/vector_exp.hpp"

namespace backstep {
namespace {

/// |a − e^(−x)| in units of the last place of e^(−x) in S.
template <class S>
double ulp_error(S x, S a) {
  const long double ref = std::exp(-static_cast<long double>(x));
  const S r = static_cast<S>(ref);
  const long double ulp =
      static_cast<long double>(std::nextafter(r, std::numeric_limits<S>::infinity())) - static_cast<long double>(r);
  return double(std::fabs(static_cast<long double>(a) - ref) / ulp);
}

template <class S, int N>
double worst_ulp(double lo, double hi, int blocks) {
  test::Rng rng(7 + N);
  double worst = 0;
  S x[N], y[N];
  for (int b = 0; b < blocks; ++b) {
    for (S& v : x) v = S(rng.uniform(lo, hi));
    detail::exp_negated<S, N>(x, y);
    for (int i = 0; i < N; ++i) worst = std::max(worst, ulp_error(x[i], y[i]));
  }
  return worst;
}

TEST(VectorExp, DoubleWithinTwoUlpOverTheNormalRange) {
  // e^(−x) for x ∈ [−709.7, 708]: from near the overflow to 3e-308.
  EXPECT_LT((worst_ulp<double, 10>(-709.7, 708.0, 100000)), 2.0);
  EXPECT_LT((worst_ulp<double, 10>(-5.0, 5.0, 100000)), 2.0);  // where a sigmoid lives
  // Odd lengths take the last element alone.
  EXPECT_LT((worst_ulp<double, 1>(-30.0, 30.0, 20000)), 2.0);
  EXPECT_LT((worst_ulp<double, 3>(-30.0, 30.0, 20000)), 2.0);
  EXPECT_LT((worst_ulp<double, 33>(-30.0, 30.0, 2000)), 2.0);
}

TEST(VectorExp, FloatWithinTwoUlp) {
  EXPECT_LT((worst_ulp<float, 10>(-88.0f, 87.0f, 100000)), 2.0);
  EXPECT_LT((worst_ulp<float, 3>(-10.0f, 10.0f, 20000)), 2.0);
}

TEST(VectorExp, SpecialValuesAsStdExp) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const double big = std::numeric_limits<double>::max();
  double x[9] = {-inf, inf, nan, -big, big, -709.8, 0.0, -0.0, 745.0};
  double y[9];
  detail::exp_negated<double, 9>(x, y);
  EXPECT_EQ(y[0], inf);   // e^(+inf)
  EXPECT_EQ(y[1], 0.0);   // e^(−inf)
  EXPECT_TRUE(std::isnan(y[2]));
  EXPECT_EQ(y[3], inf);   // overflow
  EXPECT_EQ(y[4], 0.0);   // underflow
  EXPECT_EQ(y[5], inf);   // just beyond ln(max)
  EXPECT_EQ(y[6], 1.0);
  EXPECT_EQ(y[7], 1.0);
  EXPECT_EQ(y[8], 0.0);   // e^−745 is a denormal: flushed
  // Just inside ln(max): finite and right.
  double z[2] = {-709.78, -709.0}, w[2];
  detail::exp_negated<double, 2>(z, w);
  EXPECT_TRUE(std::isfinite(w[0]));
  EXPECT_LT(ulp_error(z[0], w[0]), 2.0);
  EXPECT_LT(ulp_error(z[1], w[1]), 2.0);
  float xf[3] = {-std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN(), 200.0f}, yf[3];
  detail::exp_negated<float, 3>(xf, yf);
  EXPECT_EQ(yf[0], std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(yf[1]));
  EXPECT_EQ(yf[2], 0.0f);
}

TEST(VectorExp, FlushesToZeroOnlyBelowTheDocumentedThreshold) {
  // At and above x = −708 (e^x ≥ 3.3e-308) the result is right; below
  // −1021.5 ln 2 it may be 0, never anything else but 0 or the right value.
  double x[2] = {708.0, 708.04}, y[2];
  detail::exp_negated<double, 2>(x, y);
  EXPECT_LT(ulp_error(x[0], y[0]), 2.0);
  EXPECT_LT(ulp_error(x[1], y[1]), 2.0);
  for (double v = 708.05; v < 746; v += 0.37) {
    double a[1] = {v}, b[1];
    detail::exp_negated<double, 1>(a, b);
    EXPECT_GE(b[0], 0.0) << v;
    EXPECT_LT(b[0], 4.5e-308) << v;
  }
}

TEST(VectorExp, InPlaceIsAllowed) {
  double x[4] = {0.5, -1.0, 2.0, -3.0};
  const double ref[4] = {std::exp(-0.5), std::exp(1.0), std::exp(-2.0), std::exp(3.0)};
  detail::exp_negated<double, 4>(x, x);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(x[i], ref[i], 4e-16 * ref[i]);
}

}  // namespace
}  // namespace backstep
