// Floor 4: the paper's NN-based adaptive back-stepping controller and its
// exact-Jacobian twin: Kanayama + wheel PD whose gains a GainTuner adapts
// every period, with the sensitivity G = T_e ∂q/∂v_c from a `Source`:
//
//   KinematicSensitivity  the model's equations (perfect velocity tracking
//                         over one period)               -> "adaptive-exact"
//   DirectModel<…>        a network that learns the robot online
//                         (direct_model.hpp)             -> "adaptive-nn"
//
// A Source provides
//   void reset() noexcept;
//   Status evaluate(const PlantState&, Scalar dt) noexcept;  // the period that just ended → G
//   Mat32 sensitivity(Scalar dt) const noexcept;             // G in the frame of the start of that period
//   void learn() noexcept;                                   // learn from that period
//   void record_command(const Vec2& command, const PlantState&, const HeadingRotation&) noexcept;
//                                                            // the input of the next period (cos θ, sin θ given)
//
// Order within step k: the source evaluates period k−1 → G; the tuner
// moves the gains with e_k, G and period k−1's ∂v_c/∂α; the core computes
// the command and torque of period k with the new gains. Only then does
// the source learn from period k−1: a step that faults in the core (a
// finite input that overflows) undoes the tuner's move and skips the
// learning, so it changes neither gains nor weights.
#pragma once

#include "backstep/controller.hpp"
#include "backstep/gain_tuner.hpp"

namespace backstep {

/// G from the equations of motion under perfect velocity tracking: the
/// robot moves on the arc of the last command for one period, so G is that
/// arc's exact Jacobian (T [[1,0],[0,0],[0,1]] to first order; docs/theory.md 8.1).
template <class Scalar>
class KinematicSensitivity {
 public:
  /// Forget the last command.
  void reset() noexcept { command_.setZero(); }
  /// Nothing to evaluate: the sensitivity is known in closed form.
  Status evaluate(const PlantState<Scalar>&, Scalar) noexcept { return Status::ok; }
  /// Nothing to learn.
  void learn() noexcept {}
  /// G = T_e ∂q/∂v_c of the last command's arc over dt (arc_sensitivity).
  Mat32<Scalar> sensitivity(Scalar dt) const noexcept { return arc_sensitivity(command_, dt); }
  /// Remember the command whose arc the next period's sensitivity is of.
  void record_command(const Vec2<Scalar>& command, const PlantState<Scalar>&, const HeadingRotation<Scalar>&) noexcept {
    command_ = command;
  }

 private:
  Vec2<Scalar> command_ = Vec2<Scalar>::Zero();
};

/// Everything an adaptive back-stepping controller is configured with.
template <class Scalar>
struct AdaptiveParams {
  /// the inner loop and the initial gains
  BacksteppingParams<Scalar> backstepping;
  /// how the gains adapt
  GainTunerParams<Scalar> tuner;

  /// The first invalid parameter of either part, or no error.
  ParamError validate() const noexcept {
    ParamError e = backstepping.validate();
    if (!e.ok()) return e;
    return tuner.validate();
  }
};

/// Back-stepping whose gains descend the tracking cost each period (docs/theory.md section 7), the
/// sensitivity G taken from Source (KinematicSensitivity: exact; DirectModel: learnt).
template <class Scalar, class Source>
class AdaptiveBacksteppingController final : public Controller<Scalar> {
 public:
  /// Validates p (throws InvalidParameter); name is what name() returns ("adaptive-exact", "adaptive-nn").
  AdaptiveBacksteppingController(const AdaptiveParams<Scalar>& p, Source source, const char* name)
      : core_((throw_if_invalid(p.validate()), p.backstepping)),
        tuner_(p.tuner, p.backstepping.gains),
        source_(std::move(source)),
        name_(name) {}

  /// Adapt the gains from the error this period measures, then run the back-stepping law with them.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    // Validate everything first: a fault must leave gains and weights alone.
    if (!valid_dt(dt)) return fail(out, Status::fault_invalid_dt);
    if (!all_finite(measured) || !all_finite(ref.pose) || !is_finite(ref.v) || !is_finite(ref.omega))
      return fail(out, Status::fault_invalid_input);
    // One sincos of θ serves e_p, the rotation of G by Δθ and the source's next target.
    const HeadingRotation<Scalar> heading = HeadingRotation<Scalar>::of(measured[2]);
    const Vec3<Scalar> e = tracking_error(ref.pose, Vec3<Scalar>(measured.template head<3>()), heading);
    Status s = Status::ok;
    const typename GainTuner<Scalar>::State before = tuner_.state();
    if (has_previous_) {
      // A source that could not evaluate this period (say, a dt so small
      // its target is not finite) will not learn from it; the step goes on
      // with the last sensitivity, so its fault is not this step's.
      const Status so = source_.evaluate(measured, dt);
      if (!is_fault(so)) s |= so;
      // G is in the frame of the previous heading; the error in the current one.
      const Mat32<Scalar> G = rotate_sensitivity(source_.sensitivity(dt), heading.minus(previous_heading_));
      const Status st = tuner_.step(e, G, previous_dvc_dalpha_, dt);
      if (!is_fault(st)) s |= st;
    }
    const Status sc = core_.step_from_error(ref, measured, e, tuner_.gains(), dt, out);
    if (is_fault(sc)) {
      tuner_.restore(before);
      return fail(out, sc);
    }
    source_.learn();
    // ∂v_c/∂α of this period's command: zero (or the secant's share) where a limit clipped it.
    previous_dvc_dalpha_ = command_gain_sensitivity(e, ref.v);
    const KanayamaOutput<Scalar>& k = core_.kinematic_output();
    for (int i = 0; i < 2; ++i) {
      if (k.command[i] == k.unlimited[i]) continue;
      Scalar share = Scalar(0);
      if (tuner_.params().limited_command == LimitedCommandSensitivity::secant) {
        const Scalar last = k.command[i] - k.command_rate[i] * dt;
        const Scalar f = (k.command[i] - last) / (k.unlimited[i] - last);
        share = std::isfinite(f) ? std::min(std::max(f, Scalar(0)), Scalar(1)) : Scalar(0);
      }
      previous_dvc_dalpha_.row(i) *= share;
    }
    source_.record_command(out.command, measured, heading);
    previous_heading_ = heading;
    has_previous_ = true;
    return s | sc;
  }

  void reset(const PlantState<Scalar>& measured) noexcept override {
    core_.reset(measured);
    tuner_.reset(core_.params().gains);
    source_.reset();
    has_previous_ = false;
    previous_dvc_dalpha_.setZero();
  }

  const char* name() const noexcept override { return name_; }
  /// The gain tuner (its gains and last gradient).
  const GainTuner<Scalar>& tuner() const noexcept { return tuner_; }
  /// The sensitivity source.
  const Source& source() const noexcept { return source_; }
  /// The sensitivity source, writable (e.g. to load a direct model's weights).
  Source& source() noexcept { return source_; }
  /// The inner back-stepping loop (its last kinematic and wheel outputs).
  const BacksteppingCore<Scalar>& core() const noexcept { return core_; }

 private:
  static Status fail(ControlOutput<Scalar>& out, Status s) noexcept { return fault_output(out, s); }

  BacksteppingCore<Scalar> core_;
  GainTuner<Scalar> tuner_;
  Source source_;
  const char* name_;
  Mat23<Scalar> previous_dvc_dalpha_ = Mat23<Scalar>::Zero();
  HeadingRotation<Scalar> previous_heading_;  ///< cos, sin of the heading at the last step
  bool has_previous_ = false;
};

/// adaptive-exact: the gain tuner with the exact arc sensitivity.
template <class Scalar>
using AdaptiveExactController = AdaptiveBacksteppingController<Scalar, KinematicSensitivity<Scalar>>;

}  // namespace backstep
