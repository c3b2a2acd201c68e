// Floor 1: e^x over a fixed-size block of doubles, two at a time with the
// x86-64 baseline instruction set (SSE2).
//
// Why not Eigen's .exp(): for double it rebuilds 2^n with a generic ldexp
// (four factors) and rounds with an emulated floor, SSE2 having neither, and
// its rational approximation ends in a division; that was half the cost of a
// SigmoidNet forward pass. Here the rounding is the 1.5·2^52 trick, 2^n is
// built with the 64-bit integer add and shift SSE2 has, the reduction is
// Cody–Waite's and the polynomial is Taylor's to a degree where its
// truncation is below one ulp:
//
//     n = round(x / ln 2),  r = x − n ln2_hi − n ln2_lo,  |r| ≤ ln 2 / 2
//     e^x = 2^(n−1) · 2 · Σ_{k≤13} r^k / k!,   truncation ≤ 4e-18 (relative)
//
// Measured against a long-double exp (test_vector_exp.cpp): under 2 ulp
// for x ≥ −708. Special values as std::exp: x above ln(max) and +Inf give
// +Inf, −Inf gives 0, NaN gives NaN; below x = −1021.5 ln 2 ≈ −708.05 the
// result is 0 where exp would give a number below 4.5e-308.
//
// ARM64 (AArch64, whose Advanced SIMD is its baseline as SSE2 is x86-64's)
// runs the same algorithm on float64x2_t, operation for operation, so its
// results are the x86-64 ones bit for bit, provided the compiler fuses no
// multiply-add into the polynomial (-ffp-contract=off: the project's ARM64
// builds set it, CMakeLists.txt) and the batch kernel's NEON lanes match it.
//
// Float, and targets with neither (the firmware build), use Eigen's .exp(),
// which is already fast there (its float version has the integer
// instructions it needs). Real-time safe: no libm call, no branch on data.
//
// The firmware build is the exception for float: with BACKSTEP_FLOAT_EXP = 1
// (the default on a Cortex-M, ARM's M profile) float takes float_exp.hpp's
// exp_float one element at a time, because there Eigen has no SIMD
// and calls libm's expf. Elsewhere the default is 0: the host builds, and
// their logs, do not depend on it.
#pragma once

#include <Eigen/Core>

#include <type_traits>

#include "backstep/float_exp.hpp"

#if !defined(BACKSTEP_FLOAT_EXP)
#if defined(__ARM_ARCH_PROFILE) && __ARM_ARCH_PROFILE == 'M'
/// 1: exp_negated<float> uses detail::exp_float (float_exp.hpp); 0: Eigen's
/// .exp(). Defaults to 1 on a Cortex-M and 0 elsewhere; define it to choose.
#define BACKSTEP_FLOAT_EXP 1
#else
#define BACKSTEP_FLOAT_EXP 0
#endif
#endif

#if defined(__SSE2__)
#include <emmintrin.h>
#define BACKSTEP_SSE2_EXP 1
#else
#define BACKSTEP_SSE2_EXP 0
#endif
#if !BACKSTEP_SSE2_EXP && defined(__aarch64__) && defined(__ARM_NEON)
#include <arm_neon.h>
#define BACKSTEP_NEON_EXP 1
#else
#define BACKSTEP_NEON_EXP 0
#endif

namespace backstep {
namespace detail {

#if BACKSTEP_SSE2_EXP
/// e^x for two doubles (see the file comment).
inline __m128d exp_pd(__m128d x) noexcept {
  // Clamp to where n ∈ [−1022, 1024]: beyond ln(max), p·2^1024 overflows to
  // +Inf by itself; at n = −1022 the exponent field of 2^(n−1) is 0, so the
  // result is 0. MINPD/MAXPD return their second operand when one is NaN:
  // the bound goes first so that a NaN x stays NaN.
  __m128d xc = _mm_min_pd(_mm_set1_pd(710.0), x);
  xc = _mm_max_pd(_mm_set1_pd(-708.7), xc);
  // t − 1.5·2^52 is round(x log2 e), and the low bits of t hold it as an integer.
  const __m128d round = _mm_set1_pd(6755399441055744.0);
  const __m128d t = _mm_add_pd(_mm_mul_pd(xc, _mm_set1_pd(1.4426950408889634)), round);
  const __m128d n = _mm_sub_pd(t, round);
  const __m128i k = _mm_sub_epi64(_mm_castpd_si128(t), _mm_castpd_si128(round));
  // ln2_hi has 16 significant bits, so n·ln2_hi is exact.
  __m128d r = _mm_sub_pd(xc, _mm_mul_pd(n, _mm_set1_pd(0.693145751953125)));
  r = _mm_sub_pd(r, _mm_mul_pd(n, _mm_set1_pd(1.4286068203094172e-06)));
  // Σ r^k / k!, k ≤ 13.
  static constexpr double c[14] = {
      1.0, 1.0, 0.5, 0.16666666666666666,
      0.041666666666666664, 0.008333333333333333, 0.001388888888888889, 0.0001984126984126984,
      2.48015873015873e-05, 2.7557319223985893e-06, 2.755731922398589e-07, 2.505210838544172e-08,
      2.08767569878681e-09, 1.6059043836821613e-10,
  };
  // Estrin's scheme, not Horner's: the chain of dependent operations is
  // 12 deep instead of 26, and a control step waits on this chain. The
  // leading 1 + r is added last, so the small terms do not lose to its
  // rounding (Horner's accuracy: under 2 ulp).
  auto lin = [&](int i) { return _mm_add_pd(_mm_set1_pd(c[i]), _mm_mul_pd(_mm_set1_pd(c[i + 1]), r)); };
  const __m128d r2 = _mm_mul_pd(r, r), r4 = _mm_mul_pd(r2, r2);
  const __m128d q1 = _mm_add_pd(lin(4), _mm_mul_pd(r2, lin(6)));    // Σ_{4..7} / r⁴
  const __m128d q2 = _mm_add_pd(lin(8), _mm_mul_pd(r2, lin(10)));   // Σ_{8..11} / r⁸
  const __m128d s1 = _mm_add_pd(q2, _mm_mul_pd(r4, lin(12)));       // Σ_{8..13} / r⁸
  const __m128d high = _mm_mul_pd(r4, _mm_add_pd(q1, _mm_mul_pd(r4, s1)));  // Σ_{4..13}
  const __m128d tail = _mm_add_pd(_mm_mul_pd(r2, lin(2)), high);  // Σ_{2..13}
  const __m128d p = _mm_add_pd(_mm_set1_pd(1.0), _mm_add_pd(r, tail));
  // 2^(n−1) from its exponent field (n − 1 + 1023) << 52, then · 2: n = 1024 fits.
  const __m128i field = _mm_slli_epi64(_mm_add_epi64(k, _mm_set1_epi64x(1022)), 52);
  return _mm_mul_pd(_mm_mul_pd(p, _mm_castsi128_pd(field)), _mm_set1_pd(2.0));
}
#endif

#if BACKSTEP_NEON_EXP
/// e^x for two doubles: exp_pd above on ARM64, step for step. The clamps
/// are compare-and-select, as MINPD/MAXPD are ((b < x) ? b : x), so that a
/// NaN passes as it does there (FMIN/FMAX would quieten a signalling one).
inline float64x2_t exp_pd(float64x2_t x) noexcept {
  const float64x2_t hi = vdupq_n_f64(710.0), lo = vdupq_n_f64(-708.7);
  float64x2_t xc = vbslq_f64(vcltq_f64(hi, x), hi, x);
  xc = vbslq_f64(vcgtq_f64(lo, xc), lo, xc);
  const float64x2_t round = vdupq_n_f64(6755399441055744.0);
  const float64x2_t t = vaddq_f64(vmulq_f64(xc, vdupq_n_f64(1.4426950408889634)), round);
  const float64x2_t n = vsubq_f64(t, round);
  const int64x2_t k = vsubq_s64(vreinterpretq_s64_f64(t), vreinterpretq_s64_f64(round));
  float64x2_t r = vsubq_f64(xc, vmulq_f64(n, vdupq_n_f64(0.693145751953125)));
  r = vsubq_f64(r, vmulq_f64(n, vdupq_n_f64(1.4286068203094172e-06)));
  static constexpr double c[14] = {
      1.0, 1.0, 0.5, 0.16666666666666666,
      0.041666666666666664, 0.008333333333333333, 0.001388888888888889, 0.0001984126984126984,
      2.48015873015873e-05, 2.7557319223985893e-06, 2.755731922398589e-07, 2.505210838544172e-08,
      2.08767569878681e-09, 1.6059043836821613e-10,
  };
  auto lin = [&](int i) { return vaddq_f64(vdupq_n_f64(c[i]), vmulq_f64(vdupq_n_f64(c[i + 1]), r)); };
  const float64x2_t r2 = vmulq_f64(r, r), r4 = vmulq_f64(r2, r2);
  const float64x2_t q1 = vaddq_f64(lin(4), vmulq_f64(r2, lin(6)));
  const float64x2_t q2 = vaddq_f64(lin(8), vmulq_f64(r2, lin(10)));
  const float64x2_t s1 = vaddq_f64(q2, vmulq_f64(r4, lin(12)));
  const float64x2_t high = vmulq_f64(r4, vaddq_f64(q1, vmulq_f64(r4, s1)));
  const float64x2_t tail = vaddq_f64(vmulq_f64(r2, lin(2)), high);
  const float64x2_t p = vaddq_f64(vdupq_n_f64(1.0), vaddq_f64(r, tail));
  const int64x2_t field = vshlq_n_s64(vaddq_s64(k, vdupq_n_s64(1022)), 52);
  return vmulq_f64(vmulq_f64(p, vreinterpretq_f64_s64(field)), vdupq_n_f64(2.0));
}
#endif

/// out[i] = e^(−x[i]) for i < N (the sigmoid's exponential). Aliasing x
/// and out is allowed.
template <class Scalar, int N>
inline void exp_negated(const Scalar* x, Scalar* out) noexcept {
  static_assert(std::is_floating_point_v<Scalar>, "exp_negated needs a floating-point Scalar");
#if BACKSTEP_FLOAT_EXP
  if constexpr (std::is_same_v<Scalar, float>) {
    for (int i = 0; i < N; ++i) out[i] = exp_float(-x[i]);
    return;
  }
#endif
#if BACKSTEP_SSE2_EXP
  if constexpr (std::is_same_v<Scalar, double>) {
    const __m128d sign = _mm_set1_pd(-0.0);
    int i = 0;
    for (; i + 2 <= N; i += 2) _mm_storeu_pd(out + i, exp_pd(_mm_xor_pd(_mm_loadu_pd(x + i), sign)));
    if (i < N) {  // odd N: the last one alone
      double last[2] = {-x[i], 0.0};
      _mm_storeu_pd(last, exp_pd(_mm_loadu_pd(last)));
      out[i] = last[0];
    }
    return;
  }
#elif BACKSTEP_NEON_EXP
  if constexpr (std::is_same_v<Scalar, double>) {
    int i = 0;
    for (; i + 2 <= N; i += 2) vst1q_f64(out + i, exp_pd(vnegq_f64(vld1q_f64(x + i))));
    if (i < N) {  // odd N: the last one alone
      const double last[2] = {-x[i], 0.0};
      out[i] = vgetq_lane_f64(exp_pd(vld1q_f64(last)), 0);
    }
    return;
  }
#endif
  using Block = Eigen::Array<Scalar, N, 1>;
  Eigen::Map<Block> result(out);
  result = (-Eigen::Map<const Block>(x)).exp();
}

}  // namespace detail
}  // namespace backstep
