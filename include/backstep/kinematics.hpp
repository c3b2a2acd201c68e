// Floor 2: differential-drive kinematics (docs/theory.md section 2, paper eqs. 1–10).
//
// Pose q = [x, y, θ] of the axle midpoint A, body velocity ν = [v, ω],
// wheel speeds [φ̇_R, φ̇_L] in rad/s. All functions are real-time safe.
#pragma once

#include "backstep/types.hpp"

namespace backstep {

/// Wheel geometry the kinematics needs: wheel radius R and half-track L.
template <class Scalar>
struct WheelGeometry {
  Scalar wheel_radius = Scalar(0.095);  ///< R [m]
  Scalar half_track = Scalar(0.24);     ///< L [m], wheel-to-centre distance

  /// The first of R, L that is not finite and > 0, or no error.
  ParamError validate() const noexcept {
    ParamError e = check_positive("robot.wheel_radius", wheel_radius);
    if (!e.ok()) return e;
    return check_positive("robot.half_track", half_track);
  }
};

/// Forward kinematics: wheel speeds [φ̇_R, φ̇_L] → body velocity [v, ω].
template <class Scalar>
Vec2<Scalar> wheel_to_body(const WheelGeometry<Scalar>& g, const Vec2<Scalar>& wheel_speed) noexcept {
  const Scalar R = g.wheel_radius;
  return Vec2<Scalar>(R * (wheel_speed[0] + wheel_speed[1]) / Scalar(2),
                      R * (wheel_speed[0] - wheel_speed[1]) / (Scalar(2) * g.half_track));
}

/// Inverse kinematics: body velocity [v, ω] → wheel speeds [φ̇_R, φ̇_L].
template <class Scalar>
Vec2<Scalar> body_to_wheel(const WheelGeometry<Scalar>& g, const Vec2<Scalar>& body_velocity) noexcept {
  const Scalar v = body_velocity[0];
  const Scalar Lw = g.half_track * body_velocity[1];
  return Vec2<Scalar>((v + Lw) / g.wheel_radius, (v - Lw) / g.wheel_radius);
}

/// S(θ): q̇ = S(θ) ν for point A. (Paper eq. 38 prints a second column that
/// belongs to a point ahead of the axle; docs/theory.md section 13 corrects it.)
template <class Scalar>
Mat32<Scalar> velocity_map(Scalar theta) noexcept {
  Mat32<Scalar> S;
  S << std::cos(theta), Scalar(0), std::sin(theta), Scalar(0), Scalar(0), Scalar(1);
  return S;
}

/// World-frame pose rate q̇ = S(θ) ν.
template <class Scalar>
Vec3<Scalar> pose_rate(const Vec3<Scalar>& pose, const Vec2<Scalar>& body_velocity) noexcept {
  return Vec3<Scalar>(body_velocity[0] * std::cos(pose[2]), body_velocity[0] * std::sin(pose[2]),
                      body_velocity[1]);
}

/// T_e(θ): rotation of a world-frame vector into the robot frame (paper eq. 12).
template <class Scalar>
Mat3<Scalar> world_to_robot(Scalar theta) noexcept {
  const Scalar c = std::cos(theta), s = std::sin(theta);
  Mat3<Scalar> T;
  T << c, s, Scalar(0), -s, c, Scalar(0), Scalar(0), Scalar(0), Scalar(1);
  return T;
}

/// Exact-arc odometry: the pose after moving with constant [v, ω] for dt.
/// Below |ω dt| < 1e-6 (double) the arc is replaced by its Taylor expansion,
/// which avoids the 0/0 of the closed form and is exact to round-off there.
template <class Scalar>
Vec3<Scalar> integrate_arc(const Vec3<Scalar>& pose, const Vec2<Scalar>& body_velocity, Scalar dt) noexcept {
  const Scalar v = body_velocity[0], w = body_velocity[1];
  const Scalar dtheta = w * dt;
  const Scalar th = pose[2];
  // sin(θ+Δ) − sin θ = 2 cos(θ + Δ/2) sin(Δ/2); divide by Δ analytically.
  const Scalar half = dtheta / Scalar(2);
  const Scalar small = std::is_same<Scalar, float>::value ? Scalar(1e-3) : Scalar(1e-6);
  Scalar sinc_half;  // sin(Δ/2) / (Δ/2)
  if (std::abs(half) < small) {
    sinc_half = Scalar(1) - half * half / Scalar(6);
  } else {
    sinc_half = std::sin(half) / half;
  }
  const Scalar dist = v * dt * sinc_half;
  const Scalar mid = th + half;
  return Vec3<Scalar>(pose[0] + dist * std::cos(mid), pose[1] + dist * std::sin(mid),
                      wrap_angle(th + dtheta));
}

/// ∂/∂[v, ω] of the arc step `integrate_arc` over dt, expressed in the
/// robot frame at its start: the columns of T_e(θ) ∂q(t+dt)/∂[v, ω]. With
/// φ = ω dt: Δx = v dt sin φ/φ, Δy = v dt (1 − cos φ)/φ, Δθ = φ.
template <class Scalar>
Mat32<Scalar> arc_sensitivity(const Vec2<Scalar>& body_velocity, Scalar dt) noexcept {
  const Scalar v = body_velocity[0], phi = body_velocity[1] * dt;
  const Scalar small = std::is_same<Scalar, float>::value ? Scalar(2e-2) : Scalar(1e-3);
  Scalar a, b, c, d;  // sinφ/φ, (1−cosφ)/φ, (φcosφ − sinφ)/φ², (φ sinφ − 1 + cosφ)/φ²
  if (std::abs(phi) < small) {
    const Scalar p2 = phi * phi;
    a = Scalar(1) - p2 / Scalar(6);
    b = phi / Scalar(2) - phi * p2 / Scalar(24);
    c = -phi / Scalar(3) + phi * p2 / Scalar(30);
    d = Scalar(0.5) - p2 / Scalar(8);
  } else {
    const Scalar sn = std::sin(phi), cs = std::cos(phi);
    a = sn / phi;
    b = (Scalar(1) - cs) / phi;
    c = (phi * cs - sn) / (phi * phi);
    d = (phi * sn - Scalar(1) + cs) / (phi * phi);
  }
  Mat32<Scalar> G;
  G << dt * a, v * dt * dt * c, dt * b, v * dt * dt * d, Scalar(0), dt;
  return G;
}

/// cos θ and sin θ of a heading, computed once and passed on: a sincos costs
/// about as much as the rest of a control step's kinematics together.
template <class Scalar>
struct HeadingRotation {
  Scalar c = Scalar(1);  ///< cos θ
  Scalar s = Scalar(0);  ///< sin θ

  /// The rotation of heading theta (one std::cos and one std::sin).
  static HeadingRotation of(Scalar theta) noexcept { return {std::cos(theta), std::sin(theta)}; }
  /// cos and sin of (this heading − `from`'s), by angle subtraction.
  HeadingRotation minus(const HeadingRotation& from) const noexcept {
    return {c * from.c + s * from.s, s * from.c - c * from.s};
  }
  /// cos and sin of this heading + δ, by angle addition (sin_cos of δ: no
  /// libm call for a small change).
  HeadingRotation plus(Scalar delta) const noexcept {
    Scalar cd, sd;
    sin_cos(delta, sd, cd);
    return {c * cd - s * sd, s * cd + c * sd};
  }
};

/// Pose error in the robot frame, e_p = T_e(θ) (q_r − q), heading wrapped
/// (eq. 11), with cos θ, sin θ of the pose's heading given.
template <class Scalar>
Vec3<Scalar> tracking_error(const Vec3<Scalar>& reference, const Vec3<Scalar>& pose,
                            const HeadingRotation<Scalar>& heading) noexcept {
  const Scalar c = heading.c, s = heading.s;
  const Scalar dx = reference[0] - pose[0], dy = reference[1] - pose[1];
  return Vec3<Scalar>(c * dx + s * dy, -s * dx + c * dy, wrap_angle(reference[2] - pose[2]));
}

/// Pose error in the robot frame, e_p = T_e(θ) (q_r − q), heading wrapped (eq. 11).
template <class Scalar>
Vec3<Scalar> tracking_error(const Vec3<Scalar>& reference, const Vec3<Scalar>& pose) noexcept {
  return tracking_error(reference, pose, HeadingRotation<Scalar>::of(pose[2]));
}

}  // namespace backstep
