// Floor 2: the robot's dynamics (docs/theory.md section 3).
//
// Three independent routes to the body acceleration [v̇, ω̇]:
//  - `lagrange::acceleration`: the general constrained form
//    M(q) q̈ + V(q, q̇) q̇ = B τ + Aᵀ λ in q = [x, y, θ, φ_R, φ_L], reduced by
//    the null-space matrix S̄(q). V is built from the Christoffel symbols of M,
//    so nothing of the closed form is copied in.
//  - `newton_euler::acceleration`: free bodies (chassis, two wheels) with the
//    traction forces as unknowns, solved as one linear system.
//  - `ReducedDynamics`: the Lagrange reduction evaluated once at construction
//    (S̄ᵀ M S̄ is constant, the velocity term is ω times a constant matrix);
//    this is the cheap form the plant integrates.
// The tests check that all three agree to round-off.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "backstep/kinematics.hpp"

namespace backstep {

/// Physical parameters of the robot (the library's default robot, config/robot.yaml). Validated, never
/// changed by a step.
template <class Scalar>
struct RobotParams {
  Scalar chassis_mass = Scalar(17);          ///< m_c [kg]
  Scalar chassis_inertia = Scalar(0.537);    ///< I_c [kg m²] yaw, about the chassis CoM
  Scalar wheel_mass = Scalar(0.5);           ///< m_w [kg] each
  Scalar wheel_spin_inertia = Scalar(0.0023);      ///< I_w [kg m²] about the axle
  Scalar wheel_diameter_inertia = Scalar(0.0012);  ///< I_m [kg m²] about a diameter
  Scalar wheel_radius = Scalar(0.095);       ///< R [m]
  Scalar half_track = Scalar(0.24);          ///< L [m]
  Scalar com_offset = Scalar(0.05);          ///< d [m] CoM ahead of the axle midpoint A
  // The support geometry. The planar dynamics do not use it; the traction
  // and tipping limits (traction_limits.hpp) and a physics engine do.
  Scalar com_height = Scalar(0);             ///< h [m] chassis CoM above the wheel axle (0: at axle height)
  Scalar caster_offset = Scalar(0.25);       ///< c [m] caster contact ahead (+) or behind (−) the axle midpoint
  Scalar friction_coefficient = Scalar(0.8); ///< μ [-] wheel–floor (Coulomb) friction coefficient

  /// R and L, the part of the robot the kinematics needs.
  WheelGeometry<Scalar> geometry() const noexcept { return {wheel_radius, half_track}; }

  /// m = m_c + 2 m_w
  Scalar total_mass() const noexcept { return chassis_mass + Scalar(2) * wheel_mass; }
  /// I = I_c + m_c d² + 2 m_w L² + 2 I_m, yaw inertia about A
  Scalar yaw_inertia() const noexcept {
    return chassis_inertia + chassis_mass * com_offset * com_offset +
           Scalar(2) * wheel_mass * half_track * half_track + Scalar(2) * wheel_diameter_inertia;
  }

  /// Rejects parameters no rigid body could have.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = check_positive("robot.chassis_mass", chassis_mass)).ok()) return e;
    if (!(e = check_positive("robot.chassis_inertia", chassis_inertia)).ok()) return e;
    if (!(e = check_positive("robot.wheel_mass", wheel_mass)).ok()) return e;
    if (!(e = check_positive("robot.wheel_spin_inertia", wheel_spin_inertia)).ok()) return e;
    if (!(e = check_positive("robot.wheel_diameter_inertia", wheel_diameter_inertia)).ok()) return e;
    if (!(e = check_positive("robot.wheel_radius", wheel_radius)).ok()) return e;
    if (!(e = check_positive("robot.half_track", half_track)).ok()) return e;
    if (!(e = check_finite("robot.com_offset", com_offset)).ok()) return e;
    if (!(e = check_finite("robot.com_height", com_height)).ok()) return e;
    if (!(com_height > -wheel_radius))
      return {"robot.com_height", double(com_height), "> -robot.wheel_radius (the centre of mass above the floor)"};
    if (!std::isfinite(caster_offset) || caster_offset == Scalar(0))
      return {"robot.caster_offset", double(caster_offset), "a finite, non-zero distance from the axle"};
    if (!(e = check_positive("robot.friction_coefficient", friction_coefficient)).ok()) return e;
    // Perpendicular-axis theorem: a rigid wheel has I_spin ≤ 2 I_diameter
    // (equality for a thin disc). A small tolerance admits rounded inputs.
    if (wheel_spin_inertia > Scalar(2) * wheel_diameter_inertia * Scalar(1 + 1e-6))
      return {"robot.wheel_spin_inertia", double(wheel_spin_inertia),
              "<= 2 * robot.wheel_diameter_inertia (a rigid wheel's spin inertia cannot exceed "
              "the sum of its two diameter inertias)"};
    // A wheel of mass m_w and radius R has I_w ≤ m_w R² (all mass on the rim).
    if (wheel_spin_inertia > wheel_mass * wheel_radius * wheel_radius * Scalar(1 + 1e-6))
      return {"robot.wheel_spin_inertia", double(wheel_spin_inertia),
              "<= robot.wheel_mass * robot.wheel_radius^2 (no wheel has its mass beyond its rim)"};
    return {};
  }
};

/// Forces that act on the wheels besides the motors: viscous friction
/// against each wheel's spin (a torque −b_w φ̇).
template <class Scalar>
struct WheelFriction {
  Scalar viscous = Scalar(0);  ///< b_w [N m s/rad]

  /// An error unless the viscous coefficient is finite and >= 0.
  ParamError validate() const noexcept { return check_nonnegative("plant.friction.viscous", viscous); }
};

namespace lagrange {

/// A 5×5 matrix of Scalar (generalised coordinates x, y, θ, φ_R, φ_L).
template <class Scalar> using Mat5 = Eigen::Matrix<Scalar, 5, 5>;
/// A 5×2 matrix of Scalar (the null-space basis S(q)).
template <class Scalar> using Mat52 = Eigen::Matrix<Scalar, 5, 2>;
/// A 3×5 matrix of Scalar (the constraint matrix A(q)).
template <class Scalar> using Mat35 = Eigen::Matrix<Scalar, 3, 5>;

/// Every matrix of M(q) q̈ + V(q,q̇) q̇ = B τ − F(q̇) + Aᵀ(q) λ and of the
/// null-space reduction q̇ = S̄(q) η, η = [v, ω].
template <class Scalar>
struct Matrices {
  Mat5<Scalar> M;          ///< inertia matrix
  Mat5<Scalar> V;          ///< Coriolis/centripetal matrix (Christoffel form)
  Mat52<Scalar> B;         ///< input matrix: torques act on φ_R, φ_L
  Mat35<Scalar> A;         ///< constraints A(q) q̇ = 0
  Mat52<Scalar> S;         ///< null space of A: A S̄ = 0
  Mat52<Scalar> S_dot;     ///< dS̄/dt along q̇
};

/// M(q) from T = ½ m (ẋ²+ẏ²) + m_c d θ̇ (ẏ cos θ − ẋ sin θ) + ½ I θ̇² + ½ I_w (φ̇_R² + φ̇_L²).
template <class Scalar>
Mat5<Scalar> inertia_matrix(const RobotParams<Scalar>& p, Scalar theta) noexcept {
  const Scalar c = std::cos(theta), s = std::sin(theta);
  const Scalar mcd = p.chassis_mass * p.com_offset;
  Mat5<Scalar> M = Mat5<Scalar>::Zero();
  M(0, 0) = M(1, 1) = p.total_mass();
  M(0, 2) = M(2, 0) = -mcd * s;
  M(1, 2) = M(2, 1) = mcd * c;
  M(2, 2) = p.yaw_inertia();
  M(3, 3) = M(4, 4) = p.wheel_spin_inertia;
  return M;
}

/// ∂M/∂θ, the only coordinate M depends on.
template <class Scalar>
Mat5<Scalar> inertia_matrix_dtheta(const RobotParams<Scalar>& p, Scalar theta) noexcept {
  const Scalar c = std::cos(theta), s = std::sin(theta);
  const Scalar mcd = p.chassis_mass * p.com_offset;
  Mat5<Scalar> dM = Mat5<Scalar>::Zero();
  dM(0, 2) = dM(2, 0) = -mcd * c;
  dM(1, 2) = dM(2, 1) = -mcd * s;
  return dM;
}

/// V(q, q̇) with V_ij = Σ_k Γ_ijk q̇_k, Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i).
template <class Scalar>
Mat5<Scalar> coriolis_matrix(const RobotParams<Scalar>& p, Scalar theta, const Vec5<Scalar>& qdot) noexcept {
  constexpr int k_theta = 2;
  const Mat5<Scalar> dM = inertia_matrix_dtheta(p, theta);  // ∂M/∂q_k is zero for k ≠ θ
  Mat5<Scalar> V = Mat5<Scalar>::Zero();
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      Scalar v = Scalar(0);
      for (int k = 0; k < 5; ++k) {
        const Scalar dMij_dqk = (k == k_theta) ? dM(i, j) : Scalar(0);
        const Scalar dMik_dqj = (j == k_theta) ? dM(i, k) : Scalar(0);
        const Scalar dMjk_dqi = (i == k_theta) ? dM(j, k) : Scalar(0);
        v += Scalar(0.5) * (dMij_dqk + dMik_dqj - dMjk_dqi) * qdot[k];
      }
      V(i, j) = v;
    }
  return V;
}

/// All matrices at configuration angle θ and body velocity η.
template <class Scalar>
Matrices<Scalar> matrices(const RobotParams<Scalar>& p, Scalar theta, const Vec2<Scalar>& eta) noexcept {
  const Scalar c = std::cos(theta), s = std::sin(theta);
  const Scalar R = p.wheel_radius, L = p.half_track;
  Matrices<Scalar> m;
  m.M = inertia_matrix(p, theta);
  m.B.setZero();
  m.B(3, 0) = m.B(4, 1) = Scalar(1);
  // No lateral slip at A; each wheel rolls without slipping.
  m.A << -s, c, 0, 0, 0,  //
      c, s, L, -R, 0,     //
      c, s, -L, 0, -R;
  m.S << c, 0, s, 0, 0, 1, 1 / R, L / R, 1 / R, -L / R;
  const Vec5<Scalar> qdot = m.S * eta;
  m.V = coriolis_matrix(p, theta, qdot);
  const Scalar w = eta[1];  // dS̄/dt = θ̇ ∂S̄/∂θ
  m.S_dot.setZero();
  m.S_dot(0, 0) = -s * w;
  m.S_dot(1, 0) = c * w;
  return m;
}

/// Generalised friction force F(q̇): viscous torque on each wheel's spin.
template <class Scalar>
Vec5<Scalar> friction_force(const WheelFriction<Scalar>& f, const Vec5<Scalar>& qdot) noexcept {
  Vec5<Scalar> F = Vec5<Scalar>::Zero();
  F[3] = f.viscous * qdot[3];
  F[4] = f.viscous * qdot[4];
  return F;
}

/// η̇ from S̄ᵀ M S̄ η̇ + S̄ᵀ (M dS̄/dt + V S̄) η = S̄ᵀ (B τ − F).
/// `wheel_torque` is the net motor torque [τ_R, τ_L] (disturbance included).
template <class Scalar>
Vec2<Scalar> acceleration(const RobotParams<Scalar>& p, const WheelFriction<Scalar>& f, Scalar theta,
                          const Vec2<Scalar>& eta, const Vec2<Scalar>& wheel_torque) noexcept {
  const Matrices<Scalar> m = matrices(p, theta, eta);
  const Mat2<Scalar> M_bar = m.S.transpose() * m.M * m.S;
  const Vec2<Scalar> V_bar_eta = m.S.transpose() * (m.M * m.S_dot + m.V * m.S) * eta;
  const Vec2<Scalar> input = m.S.transpose() * (m.B * wheel_torque - friction_force(f, Vec5<Scalar>(m.S * eta)));
  return M_bar.ldlt().solve(input - V_bar_eta);
}

/// The constraint forces Aᵀλ that keep q̈ on the constraint manifold (the
/// multipliers λ: lateral force at A, then the two wheels' rolling forces).
template <class Scalar>
Vec3<Scalar> constraint_multipliers(const RobotParams<Scalar>& p, const WheelFriction<Scalar>& f,
                                    Scalar theta, const Vec2<Scalar>& eta,
                                    const Vec2<Scalar>& wheel_torque) noexcept {
  const Matrices<Scalar> m = matrices(p, theta, eta);
  const Vec2<Scalar> eta_dot = acceleration(p, f, theta, eta, wheel_torque);
  const Vec5<Scalar> qdot = m.S * eta;
  const Vec5<Scalar> qddot = m.S * eta_dot + m.S_dot * eta;
  const Vec5<Scalar> residual = m.M * qddot + m.V * qdot - m.B * wheel_torque + friction_force(f, qdot);
  // Aᵀ λ = residual; A has full row rank, so λ is the least-squares solution.
  return (m.A * m.A.transpose()).ldlt().solve(m.A * residual);
}

}  // namespace lagrange

namespace newton_euler {

/// Traction forces and accelerations from the free-body equations.
template <class Scalar>
struct Solution {
  Vec2<Scalar> acceleration;    ///< [v̇, ω̇]
  Vec2<Scalar> traction_force;  ///< [F_R, F_L] ground on wheel, forward [N]
  Scalar lateral_force;         ///< constraint force at A, to the left [N]
};

/// Unknowns [v̇, ω̇, F_R, F_L]:
///   wheels   I_w φ̈_i = τ_i − b_w φ̇_i − R F_i,  φ̈_R = (v̇ + L ω̇)/R, φ̈_L = (v̇ − L ω̇)/R
///   chassis  F_R + F_L = m v̇ − m_c d ω²
///   yaw (A)  L (F_R − F_L) = I ω̇ + m_c d v ω
template <class Scalar>
Solution<Scalar> solve(const RobotParams<Scalar>& p, const WheelFriction<Scalar>& f, const Vec2<Scalar>& eta,
                       const Vec2<Scalar>& wheel_torque) noexcept {
  const Scalar R = p.wheel_radius, L = p.half_track, Iw = p.wheel_spin_inertia;
  const Scalar m = p.total_mass(), I = p.yaw_inertia(), mcd = p.chassis_mass * p.com_offset;
  const Scalar v = eta[0], w = eta[1];
  const Vec2<Scalar> wheel_speed = body_to_wheel(p.geometry(), eta);
  Eigen::Matrix<Scalar, 4, 4> A;
  Eigen::Matrix<Scalar, 4, 1> b;
  A << Iw / R, Iw * L / R, R, 0,  // right wheel
      Iw / R, -Iw * L / R, 0, R,  // left wheel
      m, 0, -1, -1,               // chassis longitudinal
      0, I, -L, L;                // yaw about A
  b << wheel_torque[0] - f.viscous * wheel_speed[0], wheel_torque[1] - f.viscous * wheel_speed[1],
      mcd * w * w, -mcd * v * w;
  const Eigen::Matrix<Scalar, 4, 1> x = A.partialPivLu().solve(b);
  Solution<Scalar> s;
  s.acceleration = x.template head<2>();
  s.traction_force = x.template tail<2>();
  s.lateral_force = m * v * w + mcd * s.acceleration[1];
  return s;
}

/// The body acceleration [v̇, ω̇] of Newton–Euler for body velocity eta and the wheel torques.
template <class Scalar>
Vec2<Scalar> acceleration(const RobotParams<Scalar>& p, const WheelFriction<Scalar>& f, const Vec2<Scalar>& eta,
                          const Vec2<Scalar>& wheel_torque) noexcept {
  return solve(p, f, eta, wheel_torque).acceleration;
}

}  // namespace newton_euler

/// The reduced model M̄ η̇ + ω N η = B̄ τ − F̄ η, with M̄, N, B̄, F̄ taken from the
/// Lagrange matrices once at construction. Real-time safe: `acceleration`
/// is a handful of multiply-adds.
template <class Scalar>
class ReducedDynamics {
 public:
  /// Precomputes M̄⁻¹, N, B̄ and F̄ for the robot and its friction (validated: throws InvalidParameter).
  explicit ReducedDynamics(const RobotParams<Scalar>& params = {}, const WheelFriction<Scalar>& friction = {})
      : params_(params), friction_(friction) {
    throw_if_invalid(params.validate());
    throw_if_invalid(friction.validate());
    // S̄ᵀMS̄ and S̄ᵀ(M dS̄/dt + V S̄) do not depend on θ; evaluate at θ = 0.
    const Vec2<Scalar> unit_turn(Scalar(0), Scalar(1));
    const auto m = lagrange::matrices(params, Scalar(0), unit_turn);
    const Mat2<Scalar> M_bar = m.S.transpose() * m.M * m.S;
    M_bar_inv_ = M_bar.inverse();
    // The velocity term is ω·N·η; at ω = 1 its matrix is N itself.
    N_ = m.S.transpose() * (m.M * m.S_dot + m.V * m.S);
    B_bar_ = m.S.transpose() * m.B;
    Mat2<Scalar> friction_map;  // S̄ᵀ diag(0,0,0,b,b) S̄
    lagrange::Mat5<Scalar> Fm = lagrange::Mat5<Scalar>::Zero();
    Fm(3, 3) = Fm(4, 4) = friction.viscous;
    friction_map = m.S.transpose() * Fm * m.S;
    F_bar_ = friction_map;
    // Fold M̄⁻¹ in so the step is two small products.
    B_acc_ = M_bar_inv_ * B_bar_;
    N_acc_ = M_bar_inv_ * N_;
    F_acc_ = M_bar_inv_ * F_bar_;
  }

  /// [v̇, ω̇] for body velocity η and net wheel torque τ. Real-time safe.
  Vec2<Scalar> acceleration(const Vec2<Scalar>& eta, const Vec2<Scalar>& wheel_torque) const noexcept {
    return acceleration_from_input(eta, input_acceleration(wheel_torque));
  }
  /// The torque's part of the acceleration, M̄⁻¹ B̄ τ: an integrator holding τ
  /// over a period computes it once. Real-time safe.
  Vec2<Scalar> input_acceleration(const Vec2<Scalar>& wheel_torque) const noexcept { return B_acc_ * wheel_torque; }
  /// [v̇, ω̇] from that part and η: u − M̄⁻¹ (ω N + F̄) η. Real-time safe.
  Vec2<Scalar> acceleration_from_input(const Vec2<Scalar>& eta, const Vec2<Scalar>& input) const noexcept {
    return input - (eta[1] * N_acc_ + F_acc_) * eta;
  }

  /// The robot it was built for.
  const RobotParams<Scalar>& params() const noexcept { return params_; }
  /// The wheel friction it was built with.
  const WheelFriction<Scalar>& friction() const noexcept { return friction_; }
  /// M̄ = S̄ᵀ M S̄ (diagonal: M_v, M_ω) and its inverse.
  Mat2<Scalar> mass_matrix() const noexcept { return M_bar_inv_.inverse(); }
  /// M̄⁻¹, precomputed.
  const Mat2<Scalar>& mass_matrix_inverse() const noexcept { return M_bar_inv_; }
  /// The velocity term is ω N η.
  const Mat2<Scalar>& coriolis_factor() const noexcept { return N_; }
  /// B̄ = S̄ᵀ B maps wheel torques to generalised body forces.
  const Mat2<Scalar>& input_matrix() const noexcept { return B_bar_; }
  /// F̄, the viscous wheel friction in body coordinates.
  const Mat2<Scalar>& friction_matrix() const noexcept { return F_bar_; }

 private:
  RobotParams<Scalar> params_;
  WheelFriction<Scalar> friction_;
  Mat2<Scalar> M_bar_inv_, N_, B_bar_, F_bar_, B_acc_, N_acc_, F_acc_;
};

/// Kinetic energy of the moving robot, ½ ηᵀ M̄ η (constraint forces do no work).
template <class Scalar>
Scalar kinetic_energy(const RobotParams<Scalar>& p, const Vec2<Scalar>& eta) noexcept {
  const auto m = lagrange::matrices(p, Scalar(0), eta);
  const Vec5<Scalar> qdot = m.S * eta;
  return Scalar(0.5) * qdot.dot(m.M * qdot);
}

}  // namespace backstep
