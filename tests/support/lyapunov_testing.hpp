// Kanayama's Lyapunov function measured along a motion: the rate a test
// compares with the closed form, by finite differences of V over the robot's
// and the reference's own motion (shared by the forward and reverse tests).
#pragma once

#include "backstep/kanayama.hpp"
#include "backstep/rk4.hpp"

namespace backstep::test {

/// V at 0 and at +h, and its rate at 0, along the motion of a robot driven by
/// the command `vc` and of a reference driven by (v_r, ω_r).
struct LyapunovAlongMotion {
  double rate;        ///< dV/dt at t = 0 (fourth-order central difference)
  double value;       ///< V(0)
  double value_at_h;  ///< V(h)
};

/// The poses are integrated in double over ±h and ±2h (RK4 of the unicycle),
/// so the difference measures the law, not the scalar's round-off. Fourth
/// order: ω_c reaches tens of rad/s on random states, where the second-order
/// stencil's error h² V'''/6 is ~1e-6 of V̇.
inline LyapunovAlongMotion kanayama_lyapunov_along_motion(const Vec3<double>& q, const Vec3<double>& qr,
                                                          const Vec2<double>& vc, double v_r, double omega_r,
                                                          double k_y, double h = 1e-4) {
  const auto robot = [&](double, const Vec3<double>& x) { return pose_rate(x, vc); };
  const auto reference = [&](double, const Vec3<double>& x) { return pose_rate(x, Vec2<double>(v_r, omega_r)); };
  const auto V = [&](double t) {
    const Vec3<double> a = rk4_step(robot, 0.0, q, t), b = rk4_step(reference, 0.0, qr, t);
    return kanayama_lyapunov(tracking_error(b, a), k_y);
  };
  return {(V(-2 * h) - 8 * V(-h) + 8 * V(h) - V(2 * h)) / (12 * h), V(0), V(h)};
}

}  // namespace backstep::test
