// Floor 4: the one controller interface the simulation, the CLI, Python and
// the firmware loop share, and the fixed-gain baseline behind it
// (Kanayama's kinematic law feeding the PD wheel loop).
#pragma once

#include <memory>

#include "backstep/kanayama.hpp"
#include "backstep/plant.hpp"
#include "backstep/traction_limits.hpp"
#include "backstep/wheel_pd.hpp"

namespace backstep {

/// What a controller reports each period, besides its status.
template <class Scalar>
struct ControlOutput {
  Vec2<Scalar> torque = Vec2<Scalar>::Zero();          ///< [τ_R, τ_L] to apply over the period [N m]
  Vec2<Scalar> command = Vec2<Scalar>::Zero();         ///< [v_c, ω_c]
  Vec3<Scalar> error = Vec3<Scalar>::Zero();           ///< e_p = [e_x, e_y, e_θ]
  Vec3<Scalar> gains = Vec3<Scalar>::Zero();           ///< [K_x, K_y, K_θ] used this period
  Vec2<Scalar> velocity_error = Vec2<Scalar>::Zero();  ///< [v_c − v, ω_c − ω]
};

/// The safe output of a faulted step: zero torque, the fault passed on.
template <class Scalar>
Status fault_output(ControlOutput<Scalar>& out, Status s) noexcept {
  out.torque.setZero();
  return s;
}

/// The interface: a reference sample, the measured state [x, y, θ, v, ω] and
/// dt in; torques and a status out. `step` is real-time safe in every
/// implementation: noexcept, allocation-free, and on a fault it outputs zero
/// torque and leaves its adapted state (gains, weights) unchanged.
template <class Scalar>
class Controller {
 public:
  virtual ~Controller() = default;
  /// One control period: torques for the reference ref and the measured state over the next dt; a fault
  /// outputs zero torque.
  virtual Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
                      ControlOutput<Scalar>& out) noexcept = 0;
  /// Back to the configured initial condition, starting from `measured`.
  virtual void reset(const PlantState<Scalar>& measured) noexcept = 0;
  /// The name used by the CLI, the config and Python ("fixed", ...).
  virtual const char* name() const noexcept = 0;
};

/// A controller around another (latency compensation, the pose filter): it
/// owns the wrapped one, which stays reachable for inspection, and takes its
/// name. A wrapper implements step() and reset() and forwards them.
template <class Scalar>
class ControllerWrapper : public Controller<Scalar> {
 public:
  /// Takes ownership of `inner`.
  explicit ControllerWrapper(std::unique_ptr<Controller<Scalar>> inner) noexcept : inner_(std::move(inner)) {}
  /// The wrapped controller's name.
  const char* name() const noexcept override { return inner_->name(); }
  /// The wrapped controller.
  const Controller<Scalar>& inner() const noexcept { return *inner_; }
  /// The wrapped controller, writable.
  Controller<Scalar>& inner() noexcept { return *inner_; }

 protected:
  std::unique_ptr<Controller<Scalar>> inner_;  ///< the wrapped controller
};

/// Everything the back-stepping baseline is configured with.
template <class Scalar>
struct BacksteppingParams {
  /// Kanayama's gains
  KanayamaGains<Scalar> gains;
  /// speed and acceleration limits of the command
  VelocityLimits<Scalar> limits;
  /// the wheel-velocity loop
  WheelPdParams<Scalar> wheel_pd;
  WheelGeometry<Scalar> geometry;  ///< the controller's nominal R and L (for inverse kinematics)
  PhysicalLimits<Scalar> physical;  ///< clip to the traction and tipping limits (controller.limits.physical)
  PostureGains<Scalar> posture;     ///< the law while the reference is at rest (controller.posture)

  /// The first invalid parameter of any part, or no error.
  ParamError validate() const noexcept {
    ParamError e;
    if (!(e = gains.validate()).ok()) return e;
    if (!(e = limits.validate()).ok()) return e;
    if (!(e = posture.validate()).ok()) return e;
    if (!(e = wheel_pd.validate()).ok()) return e;
    if (!(e = physical.validate()).ok()) return e;
    return geometry.validate();
  }
};

/// The shared inner part of every back-stepping controller: given gains,
/// run Kanayama's law, turn [v_c, ω_c] into wheel speeds and close the PD
/// loop on them. The peers that bring their own kinematic law (pure
/// pursuit, the NMPC) feed it through step_from_command. Real-time safe.
template <class Scalar>
class BacksteppingCore {
 public:
  /// Validates p (throws InvalidParameter).
  explicit BacksteppingCore(const BacksteppingParams<Scalar>& p)
      : p_((throw_if_invalid(p.validate()), p)), kinematic_(p.limits, p.posture), pd_(p.wheel_pd), physical_(p.physical) {}

  /// Start from the measured state: the last command becomes its velocity, the PD loop forgets its history.
  void reset(const PlantState<Scalar>& measured) noexcept {
    kinematic_.reset(measured.template tail<2>());
    pd_.reset();
  }

  /// Kanayama, then the wheel loop. `out.gains` is set to `gains`.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured,
              const KanayamaGains<Scalar>& gains, Scalar dt, ControlOutput<Scalar>& out) noexcept {
    if (!all_finite(measured) || !all_finite(ref.pose)) return fail(out, Status::fault_invalid_input);
    return step_from_error(ref, measured, tracking_error(ref.pose, Vec3<Scalar>(measured.template head<3>())), gains,
                           dt, out);
  }

  /// The same with e_p already computed from `ref` and `measured`.
  Status step_from_error(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured,
                         const Vec3<Scalar>& error, const KanayamaGains<Scalar>& gains, Scalar dt,
                         ControlOutput<Scalar>& out) noexcept {
    const Vec2<Scalar> velocity = measured.template tail<2>();
    if (!valid_dt(dt)) return fail(out, Status::fault_invalid_dt);
    if (!all_finite(velocity)) return fail(out, Status::fault_invalid_input);
    const Vec2<Scalar> last_command = kinematic_.last_command();
    physical_range(velocity);
    Status s = kinematic_.step_from_error(ref, error, gains, dt, kin_);
    if (is_fault(s)) return fail(out, s);
    return wheel_loop(s, last_command, velocity, gains.vector(), dt, out);
  }

  /// Another kinematic law's unlimited [v_c, ω_c] (pure pursuit's, an MPC's)
  /// through the same limits and wheel loop. `error` (e_p) and `gains` are
  /// only reported in `out`. Real-time safe; a fault changes no state.
  Status step_from_command(const Vec2<Scalar>& unlimited, const Vec3<Scalar>& error,
                           const PlantState<Scalar>& measured, const Vec3<Scalar>& gains, Scalar dt,
                           ControlOutput<Scalar>& out) noexcept {
    const Vec2<Scalar> velocity = measured.template tail<2>();
    if (!valid_dt(dt)) return fail(out, Status::fault_invalid_dt);
    if (!all_finite(velocity) || !all_finite(error)) return fail(out, Status::fault_invalid_input);
    const Vec2<Scalar> last_command = kinematic_.last_command();
    physical_range(velocity);
    const Status s = kinematic_.limit(unlimited, error, dt, kin_);
    if (is_fault(s)) return fail(out, s);
    return wheel_loop(s, last_command, velocity, gains, dt, out);
  }

  /// The parameters it was built with.
  const BacksteppingParams<Scalar>& params() const noexcept { return p_; }
  /// The kinematic law's output of the last step (error, command).
  const KanayamaOutput<Scalar>& kinematic_output() const noexcept { return kin_; }
  /// The wheel loop's output of the last step (torque, wheel-speed error).
  const WheelPdOutput<Scalar>& wheel_output() const noexcept { return pd_out_; }
  /// The wheel loop itself, with its derivative history (a copy of it steps
  /// the same loop elsewhere, e.g. closed_loop_sensitivity()).
  const WheelPd<Scalar>& wheel_pd() const noexcept { return pd_; }

 private:
  static Status fail(ControlOutput<Scalar>& out, Status s) noexcept { return fault_output(out, s); }

  // The traction and tipping limits of the moment on v̇_c (when enabled).
  void physical_range(const Vec2<Scalar>& velocity) noexcept {
    if (physical_.enabled()) {
      const Vec2<Scalar> a = physical_.acceleration_range(velocity[1]);
      kinematic_.set_acceleration_range(a[0], a[1]);
    }
  }

  // The limited command kin_ into wheel speeds and the PD loop.
  Status wheel_loop(Status s, const Vec2<Scalar>& last_command, const Vec2<Scalar>& velocity,
                    const Vec3<Scalar>& gains, Scalar dt, ControlOutput<Scalar>& out) noexcept {
    const Vec2<Scalar> wheel_cmd = body_to_wheel(p_.geometry, kin_.command);
    const Vec2<Scalar> wheel_meas = body_to_wheel(p_.geometry, velocity);
    const Status sp = pd_.step(wheel_cmd, wheel_meas, dt, pd_out_);
    if (is_fault(sp)) {
      kinematic_.reset(last_command);  // a faulted step leaves no trace in the rate limiter
      return fail(out, sp);
    }
    out.torque = physical_.clip(pd_out_.torque, s);
    pd_.limited(pd_out_.torque, out.torque);  // the traction limits clipped it: no windup
    out.command = kin_.command;
    out.error = kin_.error;
    out.gains = gains;
    out.velocity_error = kin_.command - velocity;
    return s | sp;
  }

  BacksteppingParams<Scalar> p_;
  KanayamaController<Scalar> kinematic_;
  WheelPd<Scalar> pd_;
  PhysicalLimiter<Scalar> physical_;
  KanayamaOutput<Scalar> kin_;
  WheelPdOutput<Scalar> pd_out_;
};

/// The paper's baseline: back-stepping with constant gains ("fixed").
template <class Scalar>
class FixedGainController final : public Controller<Scalar> {
 public:
  /// Validates p (throws InvalidParameter).
  explicit FixedGainController(const BacksteppingParams<Scalar>& p = {}) : core_(p) {}

  /// The back-stepping law with the fixed gains.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    return core_.step(ref, measured, core_.params().gains, dt, out);
  }
  void reset(const PlantState<Scalar>& measured) noexcept override { core_.reset(measured); }
  const char* name() const noexcept override { return "fixed"; }
  /// The back-stepping loop (its last outputs).
  const BacksteppingCore<Scalar>& core() const noexcept { return core_; }

 private:
  BacksteppingCore<Scalar> core_;
};

}  // namespace backstep
