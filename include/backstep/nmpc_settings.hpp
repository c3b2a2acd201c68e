// Floor 5 (scenario data): the settings of "nmpc", the nonlinear MPC on the
// unicycle that bindings/python/backstep/nmpc.py solves with CasADi/IPOPT
// (a reference controller that runs in Python, not in the real-time core).
// They live in the scenario like every other controller's, so a bad value
// fails at load with the file and line, and the C++ side only validates
// them.
//
// Over the horizon t_k = t + k h, k = 0 … N, with states q_k = [x, y, θ]
// (q_0 measured) and inputs u_k = [v_k, ω_k] held over [t_k, t_k+1):
//   min  h Σ_{k=1..N} ℓ_q(k) + w_N ℓ_q(N) + h Σ_{k=0..N−1} ℓ_u(k)
//   ℓ_q = q_p |p_k − p_r(t_k)|² + q_θ 2 (1 − cos(θ_k − θ_r(t_k)))
//   ℓ_u = r_v (v_k − v_r)² + r_ω (ω_k − ω_r)² + r_a ((v_k − v_k−1)/h)² + r_α ((ω_k − ω_k−1)/h)²
//   s.t. q_k+1 = RK4 of the unicycle over h,  |v_k| ≤ v_max, |ω_k| ≤ ω_max,
//        |v_k − v_k−1| ≤ a_max h, |ω_k − ω_k−1| ≤ α_max h  (u_−1: the last command)
// with the scenario's controller.limits. It is re-solved every h (h a
// multiple of the control period) and u_0 is held in between.
#pragma once

#include "backstep/types.hpp"

namespace backstep {

/// The NMPC's horizon, weights and solver settings (config: controller.nmpc.*), solved in Python.
struct NmpcSettings {
  int horizon = 20;       ///< N steps
  double step = 0.05;     ///< h [s]: model step and re-solve interval
  double position_weight = 10;              ///< q_p [1/(m² s)]
  double heading_weight = 1;                ///< q_θ [1/s]
  double speed_weight = 0.1;                ///< r_v [s/m²]: v_k − v_r
  double turn_rate_weight = 0.1;            ///< r_ω [s/rad²]: ω_k − ω_r
  double acceleration_weight = 0.01;        ///< r_a [s³/m²]: (v_k − v_k−1)/h
  double angular_acceleration_weight = 0.001;  ///< r_α [s³/rad²]: (ω_k − ω_k−1)/h
  double terminal_weight = 0.5;             ///< w_N [s]: extra weight of the last state
  int max_iterations = 100;  ///< IPOPT max_iter: a solve stopped there falls back to the last command
  double tolerance = 1e-6;   ///< IPOPT tol
  bool warm_start = true;    ///< start each solve from the last solution, shifted (primal and multipliers)

  /// The first invalid setting, naming its key (ok() when all are valid).
  ParamError validate() const noexcept {
    ParamError e;
    if (horizon < 1 || horizon > 500) return {"controller.nmpc.horizon", double(horizon), "an integer in [1, 500]"};
    if (!(e = check_positive("controller.nmpc.step", step)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.position", position_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.heading", heading_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.speed", speed_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.turn_rate", turn_rate_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.acceleration", acceleration_weight)).ok()) return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.angular_acceleration", angular_acceleration_weight)).ok())
      return e;
    if (!(e = check_nonnegative("controller.nmpc.weights.terminal", terminal_weight)).ok()) return e;
    if (position_weight + heading_weight == 0)
      return {"controller.nmpc.weights.position", position_weight, "> 0 when weights.heading is 0 (nothing to track)"};
    if (max_iterations < 1 || max_iterations > 100000)
      return {"controller.nmpc.max_iterations", double(max_iterations), "an integer in [1, 100000]"};
    return check_positive("controller.nmpc.tolerance", tolerance);
  }

  /// Control periods per solve; 0 when h is not a whole number of them.
  long periods_per_solve(double control_period) const noexcept {
    const double r = step / control_period;
    const long n = long(std::llround(r));
    return (n >= 1 && std::abs(r - double(n)) <= 1e-9 * r) ? n : 0;
  }
};

}  // namespace backstep
