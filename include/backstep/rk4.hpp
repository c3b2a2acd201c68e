// Floor 1: a generic fixed-step fourth-order Runge–Kutta integrator.
//
// Real-time safe: fixed-size states only, no allocation, noexcept as long as
// the derivative is. The derivative is any callable f(t, x) -> dx/dt.
#pragma once

#include <utility>

namespace backstep {

/// One classical RK4 step of size h from (t, x).
template <class Scalar, class State, class Derivative>
State rk4_step(Derivative&& f, Scalar t, const State& x, Scalar h) noexcept(noexcept(f(t, x))) {
  const Scalar half = h / Scalar(2);
  const State k1 = f(t, x);
  const State k2 = f(t + half, State(x + half * k1));
  const State k3 = f(t + half, State(x + half * k2));
  const State k4 = f(t + h, State(x + h * k3));
  return State(x + (h / Scalar(6)) * (k1 + Scalar(2) * (k2 + k3) + k4));
}

/// `steps` RK4 steps covering [t, t + duration].
template <class Scalar, class State, class Derivative>
State rk4_integrate(Derivative&& f, Scalar t, const State& x, Scalar duration, int steps) noexcept(
    noexcept(f(t, x))) {
  const Scalar h = duration / Scalar(steps);
  State y = x;
  for (int i = 0; i < steps; ++i) y = rk4_step(f, t + Scalar(i) * h, y, h);
  return y;
}

}  // namespace backstep
