// The lane operations of lanes.hpp for ARM64's Advanced SIMD (NEON), where
// a lane vector of two doubles is one float64x2_t register: the ARM64
// kernel unit `neon` (src/backstep_batch/CMakeLists.txt, two lanes a block
// by default) gets these instead of the generic element loops. Each is the
// same IEEE operation, bit for bit:
//   √         FSQRT (correctly rounded, as std::sqrt)
//   |x|       FABS clears the sign bit only (NaN payloads kept, as the mask)
//   any       UMAXV over the mask's 32-bit halves: nonzero where a lane is set
//   splat     DUP
// min and max stay the generic compare-and-select (FCMGT + BSL): FMIN/FMAX
// differ from std::min/std::max on NaN and on signed zeros.
//
// The scalar core on ARM64 keeps the order of operations kernel.cpp mirrors:
// Eigen's NEON packet of doubles is two wide, as SSE2's, and the ARM64
// builds fuse no multiply-add (CMakeLists.txt, -ffp-contract=off).
//
// Included by lanes.hpp (only when the unit is compiled for aarch64 with
// Advanced SIMD); like it, everything is in the unit's namespace.
#pragma once

#include <arm_neon.h>

#ifndef BACKSTEP_BATCH_NS
#error "lanes_neon.hpp belongs to a kernel unit (kernel.cpp), which defines BACKSTEP_BATCH_NS"
#endif

namespace backstep::batch::BACKSTEP_BATCH_NS {

using NeonD = Lanes<2>::D;  // the layout and register of float64x2_t
using NeonI = Lanes<2>::I;  // int64x2_t

template <>
BACKSTEP_LANE_INLINE NeonD splat<2>(double x) {
  return vdupq_n_f64(x);
}

template <>
BACKSTEP_LANE_INLINE NeonD lane_sqrt<2>(NeonD x) {
  return vsqrtq_f64(x);
}

template <>
BACKSTEP_LANE_INLINE NeonD lane_abs<NeonD>(NeonD x) {
  return vabsq_f64(x);
}

template <>
BACKSTEP_LANE_INLINE bool any<NeonI>(NeonI m) {
  return vmaxvq_u32(vreinterpretq_u32_s64(m)) != 0;
}

}  // namespace backstep::batch::BACKSTEP_BATCH_NS
