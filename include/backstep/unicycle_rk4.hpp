// Floor 2: one RK4 step of the unicycle with its exact sensitivities, the
// prediction model of the real-time NMPC (nmpc.hpp).
//
// q = [x, y, θ], u = [v, ω] held over the step, f(q, u) = [v cos θ, v sin θ, ω]:
//   k1 = f(q),  k2 = f(q + h/2 k1),  k3 = f(q + h/2 k2),  k4 = f(q + h k3)
//   q⁺ = q + h/6 (k1 + 2 k2 + 2 k3 + k4)
// exactly what bindings/python/backstep/nmpc.py builds in CasADi. The
// Jacobians A = ∂q⁺/∂q (3×3) and B = ∂q⁺/∂u (3×2) are the derivatives of
// these formulas, carried forward through the four stages (forward-mode
// differentiation by hand): the sensitivities of the discretisation the
// NMPC optimises over, not of the continuous flow, so the Gauss–Newton
// model is consistent with the cost to rounding.
//
// Each stage's heading is θ, θ + hω/2 or θ + hω (θ̇ = ω is integrated
// exactly), so the step needs one sin/cos pair of θ and the small angles
// hω/2, hω by the angle-addition formulas. Real-time safe: noexcept,
// fixed-size, no allocation.
#pragma once

#include "backstep/types.hpp"

namespace backstep {

/// One RK4 step of size h of the unicycle from q with input u into `next`;
/// with A and B non-null, also ∂next/∂q and ∂next/∂u. Real-time safe.
template <class Scalar>
void unicycle_rk4_step(const Vec3<Scalar>& q, const Vec2<Scalar>& u, Scalar h, Vec3<Scalar>& next,
                       Mat3<Scalar>* A = nullptr, Mat32<Scalar>* B = nullptr) noexcept {
  const Scalar v = u[0], w = u[1];
  const Scalar half = h / Scalar(2);
  Scalar s0, c0, sh, ch, sf, cf;
  s0 = std::sin(q[2]);
  c0 = std::cos(q[2]);
  sin_cos(half * w, sh, ch);
  sin_cos(h * w, sf, cf);
  // Headings of the stages: θ (k1), θ + hω/2 (k2, k3), θ + hω (k4).
  const Scalar s2 = s0 * ch + c0 * sh, c2 = c0 * ch - s0 * sh;
  const Scalar s4 = s0 * cf + c0 * sf, c4 = c0 * cf - s0 * sf;
  const Scalar sixth = h / Scalar(6);
  // Position: ṗ depends only on θ and v, and the stage headings do not depend on the stages' positions.
  next[0] = q[0] + sixth * v * (c0 + Scalar(4) * c2 + c4);
  next[1] = q[1] + sixth * v * (s0 + Scalar(4) * s2 + s4);
  next[2] = q[2] + h * w;
  if (A) {
    // ∂/∂θ of cos(θ + a) is −sin(θ + a): the headings all move one-for-one with θ.
    *A << Scalar(1), Scalar(0), -sixth * v * (s0 + Scalar(4) * s2 + s4),  //
        Scalar(0), Scalar(1), sixth * v * (c0 + Scalar(4) * c2 + c4),     //
        Scalar(0), Scalar(0), Scalar(1);
  }
  if (B) {
    // ∂/∂ω: stage headings θ + hω/2 (weight 4, derivative h/2) and θ + hω (derivative h).
    const Scalar dx_dw = -sixth * v * (Scalar(4) * half * s2 + h * s4);
    const Scalar dy_dw = sixth * v * (Scalar(4) * half * c2 + h * c4);
    *B << sixth * (c0 + Scalar(4) * c2 + c4), dx_dw,  //
        sixth * (s0 + Scalar(4) * s2 + s4), dy_dw,    //
        Scalar(0), h;
  }
}

}  // namespace backstep
