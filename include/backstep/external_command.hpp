// Floor 4: the wheel loop of a controller whose kinematic law runs outside
// the real-time core ("nmpc": the nonlinear MPC of
// bindings/python/backstep/nmpc.py, a reference, not firmware). The command
// [v_c, ω_c] comes from a CommandSource asked at every step with what the
// controller measured (so a planner sees the same sensors, delays and
// latency compensation as every other controller), or from set_command();
// each step puts it through the same speed and acceleration limits and the
// same PD wheel loop as the back-stepping controllers (BacksteppingCore),
// and reports the tracking error e_p the same way, so its log and metrics
// are the others'.
#pragma once

#include "backstep/controller.hpp"

namespace backstep {

/// Where an ExternalCommandController's command comes from, step by step.
/// `plan` is called with each valid step's reference sample and measured
/// state; it returns false to hold the last command (a failed solve), which
/// the step reports as Status::command_held. It must not throw. Not
/// real-time: whatever the planner costs, the step costs.
template <class Scalar>
class CommandSource {
 public:
  virtual ~CommandSource() = default;
  /// The command for this step into `command`; false holds the last one.
  virtual bool plan(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured,
                    Vec2<Scalar>& command) noexcept = 0;
};

/// The wheel loop of a command planned outside the core ("nmpc"): limits, PD loop, e_p reported.
template <class Scalar>
class ExternalCommandController final : public Controller<Scalar> {
 public:
  /// `loop`: limits, wheel PD and geometry (its gains are not used);
  /// `name`: a string with static storage ("nmpc").
  ExternalCommandController(const BacksteppingParams<Scalar>& loop, const char* name) : core_(loop), name_(name) {}

  /// The command the following steps apply, until the next call. `held`:
  /// it is the last one again because the planner failed (the steps then
  /// report Status::command_held). Real-time safe; a non-finite command
  /// makes the steps fault.
  void set_command(const Vec2<Scalar>& command, bool held = false) noexcept {
    command_ = command;
    held_ = held;
  }

  /// Ask `source` for the command at every valid step from now on
  /// (nullptr: back to set_command). Not owned; it must outlive its use.
  void set_source(CommandSource<Scalar>* source) noexcept { source_ = source; }

  /// One control period: ask the source (if set), then the limits and the wheel loop; command_held when the planner failed.
  Status step(const ReferenceSample<Scalar>& ref, const PlantState<Scalar>& measured, Scalar dt,
              ControlOutput<Scalar>& out) noexcept override {
    if (!valid_dt(dt)) return fault_output(out, Status::fault_invalid_dt);
    if (!all_finite(measured) || !all_finite(ref.pose)) return fault_output(out, Status::fault_invalid_input);
    if (source_) {
      Vec2<Scalar> c = command_;
      held_ = !source_->plan(ref, measured, c);
      if (!held_) command_ = c;
    }
    const Vec3<Scalar> e = tracking_error(ref.pose, Vec3<Scalar>(measured.template head<3>()));
    const Status s = core_.step_from_command(command_, e, measured, Vec3<Scalar>::Zero(), dt, out);
    return (held_ && !is_fault(s)) ? s | Status::command_held : s;
  }

  /// The wheel loop from `measured`; the command becomes the measured
  /// velocity (what the robot does now) until the driver sets one.
  void reset(const PlantState<Scalar>& measured) noexcept override {
    core_.reset(measured);
    command_ = measured.template tail<2>();
    held_ = false;
  }
  /// The name it was built with ("nmpc").
  const char* name() const noexcept override { return name_; }

  /// The command [v_c, ω_c] the steps apply (before the limits).
  const Vec2<Scalar>& command() const noexcept { return command_; }
  /// Whether the last step held the previous command.
  bool held() const noexcept { return held_; }
  /// The limits and wheel loop the command goes through.
  const BacksteppingCore<Scalar>& core() const noexcept { return core_; }

 private:
  BacksteppingCore<Scalar> core_;
  const char* name_;
  CommandSource<Scalar>* source_ = nullptr;
  Vec2<Scalar> command_ = Vec2<Scalar>::Zero();
  bool held_ = false;
};

}  // namespace backstep
