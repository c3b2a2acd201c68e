// detail::exp_float, the firmware's float exponential (float_exp.hpp): under
// one ulp of e^x over every float in [1, 2) and (−2, −1] (the reduced
// argument r = x − n ln 2 at the float spacing 2^−23 over all of
// [−ln 2/2, ln 2/2], for n = −3..3), over the floats where n = 0 (|x| <
// ln 2/2: r = x; every one from 1/4 up, a stride below), and over every 97th
// float of the range by bit pattern; the special values expf gives, the documented flush
// to 0 below −86.99, and both ends of the overflow.
//
// The reference is glibc's double exp of the float (correctly rounded to
// double: 2^−29 of a float ulp), the error in units of the float spacing at
// the exact value.
#include "test_support.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "backstep/float_exp.hpp"

namespace backstep {
namespace {

float from_bits(std::uint32_t b) {
  float f;
  std::memcpy(&f, &b, sizeof f);
  return f;
}

std::uint32_t bits(float f) {
  std::uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  return b;
}

/// |exp_float(x) − e^x| in units of the last place of e^x in float.
double ulp_error(float x) {
  const double ref = std::exp(static_cast<double>(x));
  const float r = static_cast<float>(ref);
  // The float spacing at the exact value: from the float below it upwards.
  const float below = static_cast<double>(r) > ref ? std::nextafter(r, 0.0f) : r;
  const double ulp = static_cast<double>(std::nextafter(below, std::numeric_limits<float>::infinity())) -
                     static_cast<double>(below);
  return std::fabs(static_cast<double>(detail::exp_float(x)) - ref) / ulp;
}

/// The worst error over the floats with bit patterns first..last (one sign),
/// every stride-th of them.
double worst_over(float first, float last, std::uint32_t stride = 1) {
  double worst = 0;
  std::uint32_t lo = bits(first), hi = bits(last);
  if (lo > hi) std::swap(lo, hi);
  for (std::uint32_t b = lo; b <= hi; b += stride) worst = std::max(worst, ulp_error(from_bits(b)));
  return worst;
}

TEST(FloatExp, FaithfulOverEveryReducedArgument) {
  // [1, 2) and (−2, −1]: n = 1..3 and −3..−1, each r of [−ln 2/2, ln 2/2] at
  // the spacing 2^−23 (the reduction's rounding included).
  EXPECT_LT(worst_over(1.0f, std::nextafter(2.0f, 0.0f)), 1.0);
  EXPECT_LT(worst_over(-1.0f, std::nextafter(-2.0f, 0.0f)), 1.0);
  // n = 0: |x| < ln 2/2, r = x itself: every float from 1/4 up, every 16th
  // from 2^−10, every 64th from 2^−30.
  EXPECT_LT(worst_over(0.25f, 0.34657f), 1.0);
  EXPECT_LT(worst_over(-0.25f, -0.34657f), 1.0);
  EXPECT_LT(worst_over(0x1p-10f, 0.25f, 16), 1.0);
  EXPECT_LT(worst_over(-0x1p-10f, -0.25f, 16), 1.0);
  EXPECT_LT(worst_over(0x1p-30f, 0x1p-10f, 64), 1.0);
  EXPECT_LT(worst_over(-0x1p-30f, -0x1p-10f, 64), 1.0);
}

TEST(FloatExp, FaithfulOverTheWholeRange) {
  // Every 97th float from 2^−40 to the overflow and to the flush (n = −125),
  // about 22 million: every n from −125 to 128.
  const float top = 88.72283f;  // the largest float whose e^x is finite
  EXPECT_LT(worst_over(0x1p-40f, top, 97), 1.0);
  EXPECT_LT(worst_over(-0x1p-40f, -86.98f, 97), 1.0);
  // Tiny arguments give 1 (to the nearest), exactly 1 at ±0.
  EXPECT_EQ(detail::exp_float(0.0f), 1.0f);
  EXPECT_EQ(detail::exp_float(-0.0f), 1.0f);
  EXPECT_EQ(detail::exp_float(0x1p-30f), 1.0f);
  EXPECT_EQ(detail::exp_float(std::numeric_limits<float>::denorm_min()), 1.0f);
  // A sign or a term wrong is far beyond an ulp: e, 1/e, e^10.
  EXPECT_LT(ulp_error(1.0f), 1.0);
  EXPECT_LT(ulp_error(-1.0f), 1.0);
  EXPECT_LT(ulp_error(10.0f), 1.0);
  EXPECT_NEAR(detail::exp_float(1.0f), 2.7182817f, 3e-7f);
}

TEST(FloatExp, SpecialValuesAsExpf) {
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(detail::exp_float(inf), inf);
  EXPECT_EQ(detail::exp_float(-inf), 0.0f);
  EXPECT_TRUE(std::isnan(detail::exp_float(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(detail::exp_float(-std::numeric_limits<float>::quiet_NaN())));
  EXPECT_EQ(detail::exp_float(std::numeric_limits<float>::max()), inf);
  EXPECT_EQ(detail::exp_float(-std::numeric_limits<float>::max()), 0.0f);
  // The overflow: finite up to the last float whose e^x is, +Inf from the next.
  const float top = 88.72283f;
  EXPECT_TRUE(std::isfinite(detail::exp_float(top)));
  EXPECT_TRUE(std::isfinite(std::exp(static_cast<double>(top))) &&
              std::exp(static_cast<double>(top)) < double(std::numeric_limits<float>::max()));
  EXPECT_EQ(detail::exp_float(std::nextafter(top, inf)), inf);
  EXPECT_GT(std::exp(static_cast<double>(std::nextafter(top, inf))), double(std::numeric_limits<float>::max()));
  for (float x = 88.73f; x < 100.0f; x += 0.25f) EXPECT_EQ(detail::exp_float(x), inf) << x;
}

TEST(FloatExp, FlushesToZeroOnlyBelowTheDocumentedThreshold) {
  // Down to −86.98 (e^x ≥ 2.1e-38, normal) the result is right (above); below
  // it, never a subnormal: 0 or a normal float within an ulp.
  for (std::uint32_t b = bits(-86.98f); b <= bits(-104.0f); b += 7) {
    const float x = from_bits(b), y = detail::exp_float(x);
    ASSERT_TRUE(y == 0.0f || (std::isnormal(y) && ulp_error(x) < 1.0)) << x << " gives " << y;
  }
  EXPECT_EQ(detail::exp_float(-87.0f), 0.0f);  // n = −126
  EXPECT_EQ(detail::exp_float(-87.6f), 0.0f);
  EXPECT_EQ(detail::exp_float(-1000.0f), 0.0f);
  EXPECT_GT(detail::exp_float(-86.9f), 0.0f);
}

}  // namespace
}  // namespace backstep
