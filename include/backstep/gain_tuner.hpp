// Floor 3: online gradient-descent tuning of Kanayama's gains (paper eqs.
// 18–36 as corrected in docs/theory.md section 7).
//
// Cost J = ½ e_pᵀ Γ e_p, gains α = [K_x, K_y, K_θ]. The error measured at
// step k responds to the gains through the command of step k−1:
//
//   ∂e_p/∂α = (−G + d e₃ᵀ G) ∂v_c/∂α,   G = T_e(θ_k) ∂q_k/∂v_c,k−1   (3×2)
//   d = [e_y, −e_x, 0]ᵀ  (the ∂T_e/∂θ term; zero in the paper's simplified form)
//   ∂v_c/∂α = [[e_x, 0, 0], [0, v_r e_y, v_r sin e_θ]]   (rows zeroed where a limit clipped)
//   ∂J/∂α = e_pᵀ Γ ∂e_p/∂α
//
// G comes from the model's equations (`kinematic_sensitivity`) or from a
// network that learned the robot (direct_model.hpp). The update is
//
//   α ← clip(α − m ⊙ (s η ⊙ ∂J/∂α / (1 + ‖∂J/∂α‖/g₀) + σ dt (α − α₀)), K_min, K_max)
//
// with per-gain rates η, the adapted-gain mask m, a soft normalisation of
// the gradient (g₀; off when 0), leakage σ towards the initial gains α₀, a
// projection that keeps every gain positive (Kanayama's stability needs it)
// and a dead zone s ∈ [0, 1] against measurement noise: with
// ρ = ‖(e_pos/δ_pos, e_θ/δ_θ)‖, s = max(0, 1 − 1/ρ), so errors the size of
// the noise move nothing and large ones adapt at the full rate, with no
// jump at the zone's edge (off when δ = 0).
//
// With `normalisation: cost` the gradient is computed with G scaled to the
// size of the kinematic one (‖G‖_F = √2 T: only G's direction counts, so a
// network whose G is a fraction of the plant's needs no rates of its own)
// and divided by ε² + e_x² + e_y² + (ℓ e_θ)² (ℓ = 1 m): ∂J/∂α grows with
// the square of the error, so without this the adaptation is ten times
// slower from a 0.3 m offset than from a 1 m one, and a rate tuned on one
// set of paths suits no other. ε (normalisation_scale) is the error below
// which the step shrinks again (with the error's square).
#pragma once

#include "backstep/kanayama.hpp"

namespace backstep {

/// Which gradient of the cost the tuner descends.
enum class GradientForm : std::uint8_t {
  paper,  ///< −e_pᵀ Γ T_e Jac_v ∂v_c/∂α (paper eq. 27, with Γ placed correctly)
  full,   ///< plus the ∂T_e/∂θ term (docs/theory.md 7.2); the default
};

/// ∂v_c/∂α of a command component that a speed or rate limit clipped.
enum class LimitedCommandSensitivity : std::uint8_t {
  zero,    ///< 0: a clipped command does not move with the gains (the local derivative); the default
  secant,  ///< the unlimited row times (c − c_last)/(c_unlimited − c_last) ∈ [0, 1], the share of the
           ///< change the limit let through: noise that makes a rate limit chatter then does not starve
           ///< the adaptation (with pose noise 5 mm it tripled the clipped periods of the circle's start)
};

/// How the gradient step is scaled (the file comment).
enum class StepNormalisation : std::uint8_t {
  none,  ///< ΔK = −η ∂J/∂K (the paper's; the default)
  cost,  ///< ΔK = −η ∂J/∂K(Ĝ) / (ε² + ‖e‖²), Ĝ = G √2 T / ‖G‖_F: one rate for every path and either G
};

/// How the gain tuner adapts (the `controller.adaptive.*` keys).
template <class Scalar>
struct GainTunerParams {
  Vec3<Scalar> cost_weights = Vec3<Scalar>(Scalar(1), Scalar(50), Scalar(1));  ///< γx, γy, γθ
  /// η per gain: the step is ΔK = −η ∂J/∂K each control period (paper eqs.
  /// 34–36). G scales with T, so a rate suits one control period.
  Vec3<Scalar> learning_rate = Vec3<Scalar>(Scalar(0), Scalar(200), Scalar(20));
  /// Which gains adapt: K_x is frozen by default, as in the paper (it only grows).
  Eigen::Matrix<bool, 3, 1> adapt = Eigen::Matrix<bool, 3, 1>(false, true, true);
  Vec3<Scalar> k_min = Vec3<Scalar>(Scalar(0.1), Scalar(1), Scalar(0.5));   ///< > 0
  /// upper bounds of the projection
  Vec3<Scalar> k_max = Vec3<Scalar>(Scalar(10), Scalar(400), Scalar(80));
  /// the paper's gradient or the full one (the default)
  GradientForm gradient = GradientForm::full;
  /// g₀: gradients much larger than this are scaled towards a step of η g₀;
  /// keeps a learning rate that suits small errors from exploding on the
  /// large initial error. 0 disables normalisation.
  Scalar gradient_scale = Scalar(0);
  /// σ [1/s]: pull towards the initial gains, so gains do not drift when the
  /// error carries no information (σ-modification). 0 disables.
  Scalar leakage = Scalar(0);
  /// ζ_min: keep the lateral error mode s² + v_r K_θ s + v_r² K_y damped,
  /// ζ = K_θ / (2 √K_y) ≥ ζ_min, by raising K_θ (or, when K_θ is frozen,
  /// capping K_y). The one-step cost rewards a stiffer lateral loop without
  /// seeing its oscillation; this projection is what stops that. 0 disables.
  Scalar min_damping = Scalar(1);
  /// [δ_pos, δ_θ] [m, rad]: the dead zone's size, about 3 σ of the
  /// measurement noise; 0 = off (a component that is 0 does not count).
  Vec2<Scalar> dead_zone = Vec2<Scalar>::Zero();
  /// What a clipped command contributes to ∂v_c/∂α (adaptive_controller.hpp).
  LimitedCommandSensitivity limited_command = LimitedCommandSensitivity::zero;
  StepNormalisation normalisation = StepNormalisation::none;  ///< how the step is scaled (the file comment)
  /// ε [m] of the cost normalisation.
  Scalar normalisation_scale = Scalar(0.05);

  /// The first parameter out of range, named by its key, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    const char* gk[3] = {"controller.adaptive.cost_weights[0]", "controller.adaptive.cost_weights[1]",
                         "controller.adaptive.cost_weights[2]"};
    const char* lr[3] = {"controller.adaptive.learning_rate.k_x", "controller.adaptive.learning_rate.k_y",
                         "controller.adaptive.learning_rate.k_theta"};
    const char* lo[3] = {"controller.adaptive.k_min.k_x", "controller.adaptive.k_min.k_y",
                         "controller.adaptive.k_min.k_theta"};
    const char* hi[3] = {"controller.adaptive.k_max.k_x", "controller.adaptive.k_max.k_y",
                         "controller.adaptive.k_max.k_theta"};
    for (int i = 0; i < 3; ++i) {
      if (!(e = check_nonnegative(gk[i], cost_weights[i])).ok()) return e;
      if (!(e = check_nonnegative(lr[i], learning_rate[i])).ok()) return e;
      if (!(e = check_positive(lo[i], k_min[i])).ok()) return e;
      if (!std::isfinite(k_max[i]) || !(k_max[i] > k_min[i]))
        return {hi[i], double(k_max[i]), "a finite value > the matching k_min"};
    }
    if (!(e = check_nonnegative("controller.adaptive.gradient_scale", gradient_scale)).ok()) return e;
    if (!(e = check_nonnegative("controller.adaptive.min_damping", min_damping)).ok()) return e;
    if (min_damping > Scalar(5)) return {"controller.adaptive.min_damping", double(min_damping), "in [0, 5]"};
    if (!(e = check_nonnegative("controller.adaptive.dead_zone[0]", dead_zone[0])).ok()) return e;
    if (!(e = check_nonnegative("controller.adaptive.dead_zone[1]", dead_zone[1])).ok()) return e;
    if (!(e = check_positive("controller.adaptive.normalisation_scale", normalisation_scale)).ok()) return e;
    return check_nonnegative("controller.adaptive.leakage", leakage);
  }
};

/// G for perfect velocity tracking over one period T (docs/theory.md 8.1): the robot
/// moves at [v_c, ω_c] for T, so T_e ∂q/∂v_c = T [[1,0],[0,0],[0,1]] in the
/// frame of the heading at the start of the period.
template <class Scalar>
Mat32<Scalar> kinematic_sensitivity(Scalar period) noexcept {
  Mat32<Scalar> G;
  G << period, Scalar(0), Scalar(0), Scalar(0), Scalar(0), period;
  return G;
}

/// Re-express G (robot frame at the start of a period) in the frame of the
/// heading at its end, Δθ later: the error is measured in that frame.
template <class Scalar>
Mat32<Scalar> rotate_sensitivity(const Mat32<Scalar>& G, const HeadingRotation<Scalar>& heading_change) noexcept {
  const Scalar c = heading_change.c, s = heading_change.s;
  Mat32<Scalar> out;
  out.row(0) = c * G.row(0) + s * G.row(1);
  out.row(1) = -s * G.row(0) + c * G.row(1);
  out.row(2) = G.row(2);
  return out;
}

/// The same for a heading change given as an angle [rad].
template <class Scalar>
Mat32<Scalar> rotate_sensitivity(const Mat32<Scalar>& G, Scalar heading_change) noexcept {
  return rotate_sensitivity(G, HeadingRotation<Scalar>::of(heading_change));
}

/// ∂v_c/∂α of Kanayama's law (paper eq. 25, "v_r sine θ" read as v_r sin e_θ).
template <class Scalar>
Mat23<Scalar> command_gain_sensitivity(const Vec3<Scalar>& e, Scalar v_r) noexcept {
  Mat23<Scalar> D;
  Scalar s, c;
  sin_cos(e[2], s, c);  // as kanayama_law
  D << e[0], Scalar(0), Scalar(0), Scalar(0), v_r * e[1], v_r * s;
  return D;
}

/// ∂J/∂α for error e (measured now), sensitivity G and the previous
/// command's ∂v_c/∂α. Real-time safe.
template <class Scalar>
Vec3<Scalar> cost_gradient(const Vec3<Scalar>& e, const Mat32<Scalar>& G, const Mat23<Scalar>& dvc_dalpha,
                           const Vec3<Scalar>& cost_weights, GradientForm form) noexcept {
  Mat32<Scalar> de_dvc = -G;
  if (form == GradientForm::full) {
    const Vec3<Scalar> d(e[1], -e[0], Scalar(0));  // ∂T_e/∂θ (q_r − q)
    de_dvc += d * G.row(2);
  }
  const Eigen::Matrix<Scalar, 1, 3> weighted = e.cwiseProduct(cost_weights).transpose();
  return (weighted * de_dvc * dvc_dalpha).transpose();
}

/// Online gradient descent on Kanayama's gains, with projection, normalisation and the damping floor
/// (docs/theory.md 7.3).
template <class Scalar>
class GainTuner {
 public:
  /// Validates params and that the initial gains lie within [k_min, k_max] (throws InvalidParameter).
  explicit GainTuner(const GainTunerParams<Scalar>& params = {},
                     const KanayamaGains<Scalar>& initial = KanayamaGains<Scalar>{})
      : p_((throw_if_invalid(params.validate()), params)) {
    throw_if_invalid(initial.validate());
    for (int i = 0; i < 3; ++i)
      if (initial.vector()[i] < p_.k_min[i] || initial.vector()[i] > p_.k_max[i])
        throw_if_invalid({i == 0 ? "controller.gains.k_x" : i == 1 ? "controller.gains.k_y" : "controller.gains.k_theta",
                          double(initial.vector()[i]), "within [controller.adaptive.k_min, controller.adaptive.k_max]"});
    reset(initial);
  }

  /// Back to the initial gains, the gradient zero.
  void reset(const KanayamaGains<Scalar>& initial) noexcept {
    nominal_ = initial.vector();
    gains_ = nominal_;
    gradient_.setZero();
  }

  /// One adaptation step from the error measured now, the sensitivity G of
  /// that error to the previous command, and that command's ∂v_c/∂α.
  /// Real-time safe. On a fault the gains are unchanged.
  Status step(const Vec3<Scalar>& error, const Mat32<Scalar>& G, const Mat23<Scalar>& dvc_dalpha, Scalar dt) noexcept {
    if (!valid_dt(dt)) return Status::fault_invalid_dt;
    if (!all_finite(error) || !all_finite(G) || !all_finite(dvc_dalpha)) return Status::fault_invalid_input;
    Vec3<Scalar> g;
    if (p_.normalisation == StepNormalisation::cost) {
      // Ĝ of the file comment; a G far smaller than the kinematic one (a
      // network that has not learnt yet) is scaled by at most 100.
      const Scalar reference = std::sqrt(Scalar(2)) * dt;
      const Scalar size = std::max(G.norm(), Scalar(0.01) * reference);
      const Scalar e2 = error.squaredNorm();
      const Scalar eps = p_.normalisation_scale;
      g = cost_gradient(error, Mat32<Scalar>(G * (reference / size)), dvc_dalpha, p_.cost_weights, p_.gradient) /
          (eps * eps + e2);
    } else {
      g = cost_gradient(error, G, dvc_dalpha, p_.cost_weights, p_.gradient);
    }
    if (!all_finite(g)) return Status::fault_invalid_input;
    gradient_ = g;
    if (p_.gradient_scale > Scalar(0)) g /= (Scalar(1) + g.norm() / p_.gradient_scale);
    if ((p_.dead_zone.array() > Scalar(0)).any()) g *= dead_zone_scale(error);
    const Vec3<Scalar> step = p_.learning_rate.cwiseProduct(g) + (p_.leakage * dt) * (gains_ - nominal_);
    Status s = Status::ok;
    for (int i = 0; i < 3; ++i) {
      if (!p_.adapt[i]) continue;
      const Scalar next = gains_[i] - step[i];
      const Scalar clipped = std::min(std::max(next, p_.k_min[i]), p_.k_max[i]);
      if (clipped != next) s |= Status::gains_clipped;
      gains_[i] = clipped;
    }
    if (p_.min_damping > Scalar(0)) s |= project_damping();
    return s;
  }

  /// What step() changes, to undo a step whose period then faulted.
  struct State {
    Vec3<Scalar> gains;     ///< [K_x, K_y, K_θ]
    Vec3<Scalar> gradient;  ///< ∂J/∂α of the last step
  };
  /// The gains and the last gradient, to restore after a faulted period.
  State state() const noexcept { return {gains_, gradient_}; }
  /// Undo the steps since state() returned s.
  void restore(const State& s) noexcept {
    gains_ = s.gains;
    gradient_ = s.gradient;
  }

  /// The current gains.
  KanayamaGains<Scalar> gains() const noexcept { return KanayamaGains<Scalar>::from_vector(gains_); }
  /// The current gains as [K_x, K_y, K_θ].
  const Vec3<Scalar>& gain_vector() const noexcept { return gains_; }
  /// ∂J/∂α of the last valid step (before normalisation).
  const Vec3<Scalar>& last_gradient() const noexcept { return gradient_; }
  /// The parameters it was built with.
  const GainTunerParams<Scalar>& params() const noexcept { return p_; }

 private:
  // K_θ ≥ 2 ζ_min √K_y within the box bounds.
  Status project_damping() noexcept {
    const Scalar need = Scalar(2) * p_.min_damping * std::sqrt(gains_[1]);
    if (gains_[2] >= need) return Status::ok;
    if (p_.adapt[2]) {
      gains_[2] = std::min(need, p_.k_max[2]);
      if (gains_[2] >= need) return Status::gains_clipped;
    }
    if (p_.adapt[1]) {
      const Scalar r = gains_[2] / (Scalar(2) * p_.min_damping);
      gains_[1] = std::max(std::min(gains_[1], r * r), p_.k_min[1]);
    }
    return Status::gains_clipped;
  }

  // s = max(0, 1 − 1/ρ) of the file comment.
  Scalar dead_zone_scale(const Vec3<Scalar>& e) const noexcept {
    Scalar rho2 = Scalar(0);
    if (p_.dead_zone[0] > Scalar(0)) rho2 += (e[0] * e[0] + e[1] * e[1]) / (p_.dead_zone[0] * p_.dead_zone[0]);
    if (p_.dead_zone[1] > Scalar(0)) rho2 += (e[2] * e[2]) / (p_.dead_zone[1] * p_.dead_zone[1]);
    return rho2 > Scalar(1) ? Scalar(1) - Scalar(1) / std::sqrt(rho2) : Scalar(0);
  }

  GainTunerParams<Scalar> p_;
  Vec3<Scalar> nominal_ = Vec3<Scalar>::Zero(), gains_ = Vec3<Scalar>::Zero(), gradient_ = Vec3<Scalar>::Zero();
};

}  // namespace backstep
