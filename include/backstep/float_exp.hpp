// Floor 1: e^x for one float in single-precision arithmetic alone, the
// sigmoid's exponential on an FPU without SIMD or double precision (the
// Cortex-M4F of the firmware build).
//
// Why: on the Cortex-M4F the networks' exponentials were newlib's expf
// calls, ten a control step, each through its errno wrapper and range
// branches. Here (a header: no libm call) every operation is a float
// multiply or add the FPv4-SP FPU executes, plus two integer operations that
// build 2^n. newlib's expf is single precision too, so the gain is small
// (make firmware-run, median control step on the circle: adaptive-nn 9 714
// -> 9 530 instructions, nn-computed-torque 9 798 -> 9 673); the rest of
// those steps is the networks' and the adaptation laws' arithmetic.
//
//     n = round(x log2 e)            (the 1.5·2^23 trick: x log2 e + 1.5·2^23
//                                     holds n in its low mantissa bits)
//     r = x − n C1 − n C2            (Cody–Waite: C1 = 0.693359375 has 9
//                                     significant bits, so n C1 is exact for
//                                     |n| ≤ 128; C1 + C2 = ln 2 to float)
//     e^x = 2^(n−1) · 2 · (1 + r + r² Σ_{k=2..7} r^(k−2) / k!)
//
// |r| ≤ ln 2 / 2 (plus the rounding of x log2 e), where the Taylor series'
// truncation after r^7 is below 5.2e-9 relative, a tenth of a float ulp; the
// 1 + r is added last so the small terms do not lose to its rounding.
//
// Error bound: under 1 ulp of the exact e^x (a faithful result) for every
// float x in [−86.98, 88.72]: measured exhaustively over all of them
// against double exp (worst 0.99 ulp); test_float_exp.cpp holds the bound
// over every float in [1, 2) and [−2, −1] (every reduced argument r) and a
// dense sample of the whole range.
//
// Special values as expf: x above ln(FLT_MAX) ≈ 88.7228 and +Inf give +Inf,
// −Inf gives 0, NaN gives NaN. Below x ≈ −125.5 ln 2 ≈ −86.99 (where n =
// −126) the result is 0 where expf gives a number below 2^−125.5 ≈ 1.7e-38:
// a sigmoid 1/(1 + e^(−b)) is 1 there either way, and no subnormal is ever
// produced. Real-time safe: no libm call, no table, no allocation.
//
// The firmware build uses it for the networks' exponentials
// (BACKSTEP_FLOAT_EXP in vector_exp.hpp); the host builds keep glibc's expf
// through Eigen, so their results do not depend on this file.
#pragma once

#include <cstdint>
#include <cstring>
#include <limits>

namespace backstep {
namespace detail {

/// e^x in float arithmetic alone (see the file comment): under 1 ulp over
/// [−86.98, 88.72], +Inf above ln(FLT_MAX), 0 below −86.99, NaN for NaN.
/// Real-time safe.
inline float exp_float(float x) noexcept {
  // NaN fails the comparison and comes out as NaN + Inf = NaN; from 89 up
  // (and between ln(FLT_MAX) and 89, below, by the final product) +Inf.
  if (!(x < 89.0f)) return x + std::numeric_limits<float>::infinity();
  if (x < -87.5f) return 0.0f;  // n ≤ −126 below; −Inf too
  constexpr float kRound = 12582912.0f;       // 1.5 · 2^23
  constexpr std::int32_t kRoundBits = 0x4B400000;  // its bit pattern
  // |x log2 e| ≤ 129 here, so t lies in [2^23, 2^24), where the float
  // spacing is 1: t is 1.5·2^23 + round(x log2 e), and n its difference.
  const float t = x * 1.44269504f + kRound;
  const float n = t - kRound;
  std::uint32_t t_bits;
  std::memcpy(&t_bits, &t, sizeof t);
  const std::int32_t k = static_cast<std::int32_t>(t_bits) - kRoundBits;  // n as an integer, −126..128
  float r = x - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  // Σ_{k=2..7} r^(k−2) / k!, Horner's scheme.
  float q = 1.98412698e-4f;  // 1/7!
  q = q * r + 1.38888889e-3f;  // 1/6!
  q = q * r + 8.33333333e-3f;  // 1/5!
  q = q * r + 4.16666667e-2f;  // 1/4!
  q = q * r + 1.66666667e-1f;  // 1/3!
  q = q * r + 0.5f;            // 1/2!
  const float p = 1.0f + (r + (r * r) * q);
  // 2^(n−1) from its exponent field n − 1 + 127, then · 2: n = 128 fits, and
  // n = −126 gives the field 0, which is the float 0. p · 2 ≥ 1.41 keeps
  // the product normal down to n = −125.
  const std::uint32_t field = static_cast<std::uint32_t>(k + 126) << 23;
  float scale;
  std::memcpy(&scale, &field, sizeof scale);
  return (p * 2.0f) * scale;
}

}  // namespace detail
}  // namespace backstep
