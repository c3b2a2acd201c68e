// sin_cos, the libm-free sine and cosine of small angles: accuracy in ulp
// against long-double sin/cos on each side of each tier's bound, and the
// special values std::sin/cos give.
#include "test_support.hpp"

#include <cmath>
#include <limits>

#include "backstep/types.hpp"

namespace backstep {
namespace {

/// |a − ref| in units of the last place of ref in S.
template <class S>
double ulp_error(long double ref, S a) {
  const S r = static_cast<S>(ref);
  const long double ulp = std::fabs(static_cast<long double>(std::nextafter(r, std::numeric_limits<S>::infinity())) -
                                    static_cast<long double>(r));
  return double(std::fabs(static_cast<long double>(a) - ref) / ulp);
}

struct Worst {
  double sin_ulp = 0, cos_ulp = 0;
};

/// Worst error over random a with lo ≤ |a| < hi, both signs.
template <class S>
Worst worst_ulp(double lo, double hi, int samples) {
  test::Rng rng(11);
  Worst w;
  for (int i = 0; i < samples; ++i) {
    const S a = S(rng.uniform(lo, hi) * (i % 2 ? -1 : 1));
    S s, c;
    sin_cos(a, s, c);
    const long double al = static_cast<long double>(a);
    w.sin_ulp = std::max(w.sin_ulp, ulp_error<S>(std::sin(al), s));
    w.cos_ulp = std::max(w.cos_ulp, ulp_error<S>(std::cos(al), c));
  }
  return w;
}

template <class S>
class SinCos : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(SinCos, Scalars);

TYPED_TEST(SinCos, WithinTwoUlpInEveryTier) {
  using S = TypeParam;
  // The bounds of the tiers are 1e-3 and 0.1: sample just below and above each.
  const double ranges[][2] = {{1e-12, 1e-6}, {1e-6, 1e-3}, {1e-3, 1.1e-3}, {1.1e-3, 0.09}, {0.09, 0.1}, {0.1, 0.11}, {0.11, 3.2}};
  for (const auto& r : ranges) {
    const Worst w = worst_ulp<S>(r[0], r[1], 20000);
    EXPECT_LT(w.sin_ulp, 2.0) << "|a| in [" << r[0] << ", " << r[1] << ")";
    EXPECT_LT(w.cos_ulp, 2.0) << "|a| in [" << r[0] << ", " << r[1] << ")";
  }
}

TYPED_TEST(SinCos, ExactAtZeroAndLikeStdBeyondTheSeries) {
  using S = TypeParam;
  S s, c;
  sin_cos(S(0), s, c);
  EXPECT_EQ(s, S(0));
  EXPECT_EQ(c, S(1));
  sin_cos(S(-0.0), s, c);
  EXPECT_TRUE(std::signbit(s));  // sin(−0) = −0
  const S inf = std::numeric_limits<S>::infinity();
  for (S a : {inf, -inf, std::numeric_limits<S>::quiet_NaN()}) {
    sin_cos(a, s, c);
    EXPECT_TRUE(std::isnan(s)) << a;
    EXPECT_TRUE(std::isnan(c)) << a;
  }
  for (S a : {S(0.5), S(-2), S(100)}) {
    sin_cos(a, s, c);
    EXPECT_EQ(s, std::sin(a));
    EXPECT_EQ(c, std::cos(a));
  }
}

}  // namespace
}  // namespace backstep
