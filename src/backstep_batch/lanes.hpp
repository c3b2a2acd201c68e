// Lane vectors for the batch kernel: N doubles, one per run, as GCC vector
// extensions. The same source gives SSE2, AVX2 or AVX-512 code depending on
// the unit's -m flags; each kernel's N is one register's width (SSE2 2,
// AVX2 4, AVX-512 8: src/backstep_batch/CMakeLists.txt). On ARM64 the
// `neon` unit takes a few operations from lanes_neon.hpp instead.
//
// Every operation here is the IEEE operation the scalar core performs on
// each lane, in the same order: + − × ÷ and √ are correctly rounded, so a
// lane computes bit for bit what the scalar code computes. That needs
// -ffp-contract=off (no fused multiply-add the scalar SSE2 code does not
// have). min and max follow std::min/std::max exactly ((b < a) ? b : a and
// (a < b) ? b : a), signed zeros included.
//
// Included only by kernel units; everything is in the namespace of the
// unit's instruction set (BACKSTEP_BATCH_NS), so the three builds of the
// same templates never share a symbol.
#pragma once

#include <cstdint>

#ifndef BACKSTEP_BATCH_NS
#error "lanes.hpp belongs to a kernel unit (kernel.cpp), which defines BACKSTEP_BATCH_NS"
#endif

#define BACKSTEP_LANE_INLINE inline __attribute__((always_inline))

namespace backstep::batch::BACKSTEP_BATCH_NS {

template <int N>
struct Lanes {
  typedef double D __attribute__((vector_size(N * sizeof(double))));
  typedef std::int64_t I __attribute__((vector_size(N * sizeof(double))));  ///< masks (−1 or 0)
  typedef std::uint64_t U __attribute__((vector_size(N * sizeof(double))));  ///< bit patterns
};

template <int N>
BACKSTEP_LANE_INLINE typename Lanes<N>::D splat(double x) {
  typename Lanes<N>::D v;
  for (int i = 0; i < N; ++i) v[i] = x;
  return v;
}

template <class D>
BACKSTEP_LANE_INLINE D select(decltype(D{} < D{}) mask, D yes, D no) {
  return mask ? yes : no;
}

/// std::min(a, b) = (b < a) ? b : a.
template <class D>
BACKSTEP_LANE_INLINE D lane_min(D a, D b) {
  return (b < a) ? b : a;
}
/// std::max(a, b) = (a < b) ? b : a.
template <class D>
BACKSTEP_LANE_INLINE D lane_max(D a, D b) {
  return (a < b) ? b : a;
}

/// |x|: the sign bit cleared, as std::abs.
template <class D>
BACKSTEP_LANE_INLINE D lane_abs(D x) {
  using I = decltype(D{} < D{});
  return (D)((I)x & (I{} + INT64_C(0x7fffffffffffffff)));
}

/// The sign bit of s on the magnitude of m.
template <class D>
BACKSTEP_LANE_INLINE D copy_sign(D m, D s) {
  using I = decltype(D{} < D{});
  const I sign = I{} + INT64_MIN;
  return (D)(((I)m & ~sign) | ((I)s & sign));
}

/// √x per lane (IEEE: exact rounding, so equal to std::sqrt).
template <int N>
BACKSTEP_LANE_INLINE typename Lanes<N>::D lane_sqrt(typename Lanes<N>::D x) {
  typename Lanes<N>::D r;
  for (int i = 0; i < N; ++i) r[i] = __builtin_sqrt(x[i]);
  return r;
}

/// Any lane set in a mask.
template <class M>
BACKSTEP_LANE_INLINE bool any(M m) {
  constexpr int n = int(sizeof(M) / sizeof(std::int64_t));
  std::int64_t acc = 0;
  for (int i = 0; i < n; ++i) acc |= m[i];
  return acc != 0;
}

/// Lanes where x is NaN or ±∞: x − x is NaN exactly there.
template <class D>
BACKSTEP_LANE_INLINE D nonfinite_marker(D x) {
  return x - x;
}

}  // namespace backstep::batch::BACKSTEP_BATCH_NS

#if defined(__aarch64__) && defined(__ARM_NEON)
#include "lanes_neon.hpp"
#endif
