// A firmware-style control loop: the library's five controllers in float,
// built without exceptions, RTTI or heap, stepped at a fixed rate by a timer
// interrupt (`control_step()`, called from SysTick_Handler in target_main.cpp,
// or from a loop in host_main.cpp for the host test). One controller runs at
// a time; firmware_init(type) chooses it.
//
// Storage: every object lives in static, suitably aligned buffers and is
// constructed by `firmware_init()` (placement new; the previous controller
// is destroyed in place, never deleted), so there is no static-initialisation
// order, no atexit registration and no allocator. The core's constructors
// validate their parameters; without exceptions an invalid set aborts
// (backstep::throw_if_invalid), which is a programming error caught by the
// host test. The step calls go to the concrete (final) classes, so they are
// direct calls: the static stack analysis (stack_report.py) sees them.
//
// The networks: randomly initialised from their seeds and trained online;
// adaptive-nn's gain tuner holds the gains for its first `warmup_periods`
// periods. Chosen over a pre-trained weights header because it needs no
// generated artifact that can drift from the library, and because
// identification.hpp (the offline trainer) uses std::vector: it stays a host
// tool. The reference is backstep::CircularTrajectory (trajectory.hpp is
// included; its std::vector-based WaypointTrajectory is never instantiated).
//
// The "robot" is a simulated plant (backstep::Plant with the
// circular_mismatch scenario's friction, disturbance and +30 % masses), a
// stand-in for the sensor read and the motor write of a real board.
#include "firmware.hpp"

#include <algorithm>
#include <cstddef>
#include <new>

#include "backstep/adaptive_controller.hpp"
#include "backstep/computed_torque.hpp"
#include "backstep/controller.hpp"
#include "backstep/direct_model.hpp"
#include "backstep/plant.hpp"
#include "backstep/trajectory.hpp"

namespace {

using S = float;
using Fixed = backstep::FixedGainController<S>;
using AdaptiveExact = backstep::AdaptiveBacksteppingController<S, backstep::KinematicSensitivity<S>>;
using AdaptiveNn = backstep::AdaptiveBacksteppingController<S, backstep::DirectModel<S>>;
using ComputedTorque = backstep::ComputedTorqueController<S>;
using NnComputedTorque = backstep::NnComputedTorqueController<S>;
using Plant = backstep::Plant<S>;
using Circle = backstep::CircularTrajectory<S>;

constexpr S kPeriod = S(0.01);  // 100 Hz
constexpr int kSubsteps = 10;
constexpr S kRadius = S(1.5), kSpeed = S(0.5);
constexpr S kLap = S(2 * EIGEN_PI) * kRadius / kSpeed;  // the reference repeats every lap [s]

template <class T>
struct StaticStorage {
  alignas(T) unsigned char bytes[sizeof(T)];
  T& get() noexcept { return *std::launder(reinterpret_cast<T*>(bytes)); }
};

// One buffer for whichever controller runs.
constexpr std::size_t kControllerSize = std::max({sizeof(Fixed), sizeof(AdaptiveExact), sizeof(AdaptiveNn),
                                                  sizeof(ComputedTorque), sizeof(NnComputedTorque)});
constexpr std::size_t kControllerAlign = std::max({alignof(Fixed), alignof(AdaptiveExact), alignof(AdaptiveNn),
                                                   alignof(ComputedTorque), alignof(NnComputedTorque)});
alignas(kControllerAlign) unsigned char g_controller_bytes[kControllerSize];
backstep::Controller<S>* g_controller = nullptr;  // the constructed one (for reset and destruction)
FirmwareController g_type = kAdaptiveNn;

template <class C>
C& controller_as() noexcept {
  return *std::launder(reinterpret_cast<C*>(g_controller_bytes));
}

StaticStorage<Plant> g_plant;
StaticStorage<Circle> g_circle;
backstep::PlantState<S> g_state;
backstep::Vec2<S> g_torque_command;  // held for the actuators until the next period
S g_t_lap = S(0);  // time within the current lap: float time would lose resolution over hours

backstep::BacksteppingParams<S> backstepping_params() noexcept { return {}; }  // the library's defaults (the circular scenario)

backstep::AdaptiveParams<S> adaptive_nn_params() noexcept {
  backstep::AdaptiveParams<S> p;
  p.tuner.learning_rate = backstep::Vec3<S>(S(0), S(1000), S(100));  // adaptive-nn's rates
  return p;
}

backstep::PlantParams<S> plant_params() noexcept {  // circular_mismatch's robot
  backstep::PlantParams<S> p;
  p.friction.viscous = S(0.05);
  p.disturbance.bias << S(0.3), S(-0.2);
  p.disturbance.amplitude << S(0.5), S(0.5);
  p.disturbance.frequency = S(0.5);
  p.disturbance.phase << S(0), S(1.57);
  backstep::RobotParams<S>& r = p.robot;
  r.chassis_mass *= S(1.3);
  r.wheel_mass *= S(1.3);
  r.chassis_inertia *= S(1.3);
  r.wheel_spin_inertia *= S(1.3);
  r.wheel_diameter_inertia *= S(1.3);
  return p;
}

// The same parameters as backstep::make_controller for circular_mismatch
// (adaptive-nn without the pre-training, see the file comment).
backstep::Controller<S>* construct_controller(FirmwareController type) noexcept {
  void* at = g_controller_bytes;
  switch (type) {
    case kFixed:
      return ::new (at) Fixed(backstepping_params());
    case kAdaptiveExact:
      return ::new (at) AdaptiveExact(backstep::AdaptiveParams<S>{}, backstep::KinematicSensitivity<S>{},
                                      "adaptive-exact");
    case kAdaptiveNn:
      return ::new (at) AdaptiveNn(adaptive_nn_params(), backstep::DirectModel<S>(), "adaptive-nn");
    case kComputedTorque:
      return ::new (at) ComputedTorque(backstep::ComputedTorqueParams<S>::from(
          backstepping_params(), backstep::RobotParams<S>{}, backstep::ComputedTorqueLoop<S>{}));
    case kNnComputedTorque:
    case kControllerCount:
      break;
  }
  return ::new (at) NnComputedTorque(
      backstep::NnComputedTorqueParams<S>::from(backstepping_params(), backstep::NnComputedTorqueLoop<S>{}));
}

template <class C>
backstep::Status step_as(const backstep::ReferenceSample<S>& ref, const backstep::PlantState<S>& measured,
                         backstep::ControlOutput<S>& out) noexcept {
  return controller_as<C>().step(ref, measured, kPeriod, out);  // C is final: a direct call
}

}  // namespace

FirmwareStats g_stats;

extern "C" void firmware_init(std::uint32_t controller) {
  if (g_controller) g_controller->~Controller();
  g_type = controller < kControllerCount ? FirmwareController(controller) : kAdaptiveNn;
  g_controller = construct_controller(g_type);
  ::new (g_plant.bytes) Plant(plant_params());
  ::new (g_circle.bytes) Circle(backstep::Vec2<S>::Zero(), kRadius, kSpeed);
  g_state.setZero();
  g_torque_command.setZero();
  g_t_lap = S(0);
  g_controller->reset(g_state);
  g_stats = FirmwareStats{};
  g_stats.controller = g_controller->name();
}

extern "C" void controller_update(void) {
  // 1. sensors (here: the simulated robot's state)
  const backstep::PlantState<S> measured = g_state;
  // 2. reference and control
  const backstep::ReferenceSample<S> ref = g_circle.get().sample(g_t_lap);
  backstep::ControlOutput<S> out;
  backstep::Status s = backstep::Status::ok;
  switch (g_type) {
    case kFixed: s = step_as<Fixed>(ref, measured, out); break;
    case kAdaptiveExact: s = step_as<AdaptiveExact>(ref, measured, out); break;
    case kAdaptiveNn: s = step_as<AdaptiveNn>(ref, measured, out); break;
    case kComputedTorque: s = step_as<ComputedTorque>(ref, measured, out); break;
    case kNnComputedTorque:
    case kControllerCount: s = step_as<NnComputedTorque>(ref, measured, out); break;
  }
  if (backstep::is_fault(s)) ++g_stats.faults;
  // 3. actuators (held until the next period)
  g_torque_command = out.torque;
  // bookkeeping
  const float ep = out.error.template head<2>().norm();
  ++g_stats.periods;
  if (g_stats.periods > 3000 && ep > g_stats.max_error_after_3000) g_stats.max_error_after_3000 = ep;
  g_stats.last_error = ep;
  g_stats.max_abs_torque = std::max(g_stats.max_abs_torque, out.torque.cwiseAbs().maxCoeff());
  g_stats.torque[0] = out.torque[0];
  g_stats.torque[1] = out.torque[1];
  for (int i = 0; i < 3; ++i) g_stats.gains[i] = out.gains[i];
}

extern "C" void robot_update(void) {
  if (backstep::is_fault(g_plant.get().step(g_state, g_torque_command, g_t_lap, kPeriod, kSubsteps)))
    ++g_stats.plant_faults;
  g_t_lap += kPeriod;
  if (g_t_lap >= kLap) g_t_lap -= kLap;
}

extern "C" void control_step(void) {
  controller_update();
  robot_update();
}
