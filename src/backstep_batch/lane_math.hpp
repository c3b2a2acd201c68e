// The core's elementary functions per lane, operation for operation:
// sin_cos and wrap_angle of include/backstep/types.hpp and the exponential
// of include/backstep/vector_exp.hpp. Where the core calls libm (sin and
// cos beyond the series tiers) each such lane calls the same libm function,
// so a lane's result is the core's result bit for bit.
//
// Included only by kernel units (see lanes.hpp).
#pragma once

#include <math.h>

#include "lanes.hpp"

namespace backstep::batch::BACKSTEP_BATCH_NS {

constexpr double kPi = 3.141592653589793238462643383279502884L;  // double(EIGEN_PI)
constexpr double kTwoPi = 2 * kPi;

/// sin a, cos a with libm in every lane (HeadingRotation::of).
template <int N>
BACKSTEP_LANE_INLINE void libm_sin_cos(typename Lanes<N>::D a, typename Lanes<N>::D& s, typename Lanes<N>::D& c) {
  for (int i = 0; i < N; ++i) {
    c[i] = ::cos(a[i]);
    s[i] = ::sin(a[i]);
  }
}

/// backstep::sin_cos per lane: the series to a⁵ below |a| < 1e-3, to a⁹
/// below 0.1, libm beyond (only the lanes there call it).
template <int N>
BACKSTEP_LANE_INLINE void sin_cos(typename Lanes<N>::D a, typename Lanes<N>::D& s, typename Lanes<N>::D& c) {
  using D = typename Lanes<N>::D;
  const D abs_a = lane_abs(a);
  const auto tiny = abs_a < 1e-3;
  const D a2 = a * a;
  const D c_short = 1.0 - a2 * (1.0 / 2 - a2 * (1.0 / 24));
  const D s_short = a * (1.0 - a2 * (1.0 / 6 - a2 * (1.0 / 120)));
  if (!any(~tiny)) {
    s = s_short;
    c = c_short;
    return;
  }
  const D c_long = 1.0 - a2 * (1.0 / 2 - a2 * (1.0 / 24 - a2 * (1.0 / 720 - a2 * (1.0 / 40320))));
  const D s_long = a * (1.0 - a2 * (1.0 / 6 - a2 * (1.0 / 120 - a2 * (1.0 / 5040 - a2 * (1.0 / 362880)))));
  s = tiny ? s_short : s_long;
  c = tiny ? c_short : c_long;
  const auto beyond = ~(abs_a < 0.1);  // NaN included, as in the core
  if (!any(beyond)) return;
  for (int i = 0; i < N; ++i)
    if (beyond[i]) {
      s[i] = ::sin(a[i]);
      c[i] = ::cos(a[i]);
    }
}

/// backstep::wrap_angle per lane, exactly, for |a + π| < 4π: there
/// fmod(a + π, 2π) is a + π ∓ 2π or a + π itself, and the subtraction is
/// exact (Sterbenz). Lanes beyond get `beyond` set (the driver runs them
/// with the scalar core).
template <int N>
BACKSTEP_LANE_INLINE typename Lanes<N>::D wrap_angle(typename Lanes<N>::D a, typename Lanes<N>::I& beyond) {
  using D = typename Lanes<N>::D;
  const auto inside = (a > -kPi) & (a <= kPi);
  if (!any(~inside)) return a;
  const D x = a + kPi;
  const D abs_x = lane_abs(x);
  beyond |= ~inside & (abs_x >= 2 * kTwoPi);
  D r = (abs_x >= kTwoPi) ? x - copy_sign(splat<N>(kTwoPi), x) : x;  // fmod(x, 2π)
  r = (r <= 0.0) ? r + kTwoPi : r;
  return inside ? a : r - kPi;
}

/// e^(−x) per lane: backstep::detail::exp_pd of −x (vector_exp.hpp),
/// the same reduction, polynomial (Estrin) and 2^n construction.
template <int N>
BACKSTEP_LANE_INLINE typename Lanes<N>::D exp_negated(typename Lanes<N>::D x_in) {
  using D = typename Lanes<N>::D;
  using U = typename Lanes<N>::U;
  const D x = -x_in;
  // _mm_min_pd(710, x) is (710 < x) ? 710 : x; _mm_max_pd(-708.7, ·) likewise.
  D xc = (710.0 < x) ? splat<N>(710.0) : x;
  xc = (-708.7 > xc) ? splat<N>(-708.7) : xc;
  const double round = 6755399441055744.0;
  const D t = xc * 1.4426950408889634 + round;
  const D n = t - round;
  const U k = (U)t - (U)splat<N>(round);
  D r = xc - n * 0.693145751953125;
  r = r - n * 1.4286068203094172e-06;
  static constexpr double c[14] = {
      1.0, 1.0, 0.5, 0.16666666666666666,
      0.041666666666666664, 0.008333333333333333, 0.001388888888888889, 0.0001984126984126984,
      2.48015873015873e-05, 2.7557319223985893e-06, 2.755731922398589e-07, 2.505210838544172e-08,
      2.08767569878681e-09, 1.6059043836821613e-10,
  };
  const auto lin = [&](int i) { return c[i] + c[i + 1] * r; };
  const D r2 = r * r, r4 = r2 * r2;
  const D q1 = lin(4) + r2 * lin(6);
  const D q2 = lin(8) + r2 * lin(10);
  const D s1 = q2 + r4 * lin(12);
  const D high = r4 * (q1 + r4 * s1);
  const D tail = r2 * lin(2) + high;
  const D p = 1.0 + (r + tail);
  const U field = (k + 1022) << 52;
  return (p * (D)field) * 2.0;
}

}  // namespace backstep::batch::BACKSTEP_BATCH_NS
