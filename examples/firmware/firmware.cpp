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
// tool.
//
// Two references, one per run (firmware_init's second argument): the
// circular scenario's circle (backstep::CircularTrajectory: radius 1.5 m
// about the origin from (0, -1.5) heading +x, 0.5 m/s), and a waypoint
// path, backstep::FixedWaypointTrajectory (fixed capacity, no heap; the
// std::vector-based WaypointTrajectory is never instantiated): a rounded
// rectangle, 4 m x 3 m with 0.75 m corners, through the circle's start pose,
// driven round at 0.5 m/s as a C¹ cubic spline, lap after lap (the waypoint
// table below). The path's validate() runs first: an invalid table is
// reported in the summary and every period counts as a fault, instead of
// the abort of a constructor.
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
using Waypoint = backstep::Waypoint<S>;
using Circle = backstep::CircularTrajectory<S>;

constexpr S kPeriod = S(0.01);  // 100 Hz
constexpr int kSubsteps = 10;

// The path: a rounded rectangle x ∈ [-2, 2], y ∈ [-1.5, 1.5], corners of
// radius 0.75 m, counter-clockwise from (0, -1.5) at 0.5 m/s. Waypoints at
// the middle and both ends of every straight and the middle of every arc,
// timed by arc length. The lap runs from the first waypoint at (0, -1.5)
// (t = 0) round to it again (t = lap); one waypoint before and one after
// give both of them the same central-difference tangent, so the spline is C¹
// across the lap boundary too.
constexpr S kSpeed = S(0.5);
constexpr S kHalfWidth = S(2), kHalfHeight = S(1.5), kCorner = S(0.75);
constexpr S kCos45 = S(0.70710678118654752);
constexpr std::size_t kLapPoints = 16;                 // waypoints per lap
constexpr std::size_t kPathPoints = kLapPoints + 3;    // the lap closed, one before and one after
constexpr std::size_t kPathCapacity = 24;
using Path = backstep::FixedWaypointTrajectory<S, kPathCapacity>;

struct PathTable {
  Waypoint points[kPathPoints];
  S lap;  // [s]
};

constexpr PathTable rounded_rectangle() noexcept {
  const S sx = kHalfWidth - kCorner, sy = kHalfHeight - kCorner;  // the straights' half lengths
  const S c = kCorner * (S(1) - kCos45);                           // an arc's middle, in from the corner
  const S xy[kLapPoints][2] = {
      {0, -kHalfHeight},         {sx, -kHalfHeight},          {kHalfWidth - c, -kHalfHeight + c},
      {kHalfWidth, -sy},         {kHalfWidth, 0},             {kHalfWidth, sy},
      {kHalfWidth - c, kHalfHeight - c}, {sx, kHalfHeight},   {0, kHalfHeight},
      {-sx, kHalfHeight},        {-kHalfWidth + c, kHalfHeight - c}, {-kHalfWidth, sy},
      {-kHalfWidth, 0},          {-kHalfWidth, -sy},          {-kHalfWidth + c, -kHalfHeight + c},
      {-sx, -kHalfHeight}};
  // Arc length from waypoint k to k + 1: half a straight, or half a corner.
  const S half_arc = S(EIGEN_PI / 4) * kCorner;
  const S lengths[kLapPoints] = {sx, half_arc, half_arc, sy, sy, half_arc, half_arc, sx,
                                 sx, half_arc, half_arc, sy, sy, half_arc, half_arc, sx};
  PathTable table{};
  table.points[0] = {-lengths[kLapPoints - 1] / kSpeed, xy[kLapPoints - 1][0], xy[kLapPoints - 1][1]};
  S t = S(0);
  for (std::size_t k = 0; k <= kLapPoints + 1; ++k) {
    table.points[k + 1] = {t, xy[k % kLapPoints][0], xy[k % kLapPoints][1]};
    if (k == kLapPoints) table.lap = t;
    t += lengths[k % kLapPoints] / kSpeed;
  }
  return table;
}

constexpr PathTable kPath = rounded_rectangle();  // in flash

constexpr S kCircleRadius = S(1.5);
constexpr S kCircleLap = S(2 * EIGEN_PI) * kCircleRadius / kSpeed;

// The time each reference repeats after [s].
constexpr S lap_of(FirmwareReference reference) noexcept { return reference == kCircle ? kCircleLap : kPath.lap; }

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
StaticStorage<Path> g_path;
StaticStorage<Circle> g_circle;
FirmwareReference g_reference = kWaypointPath;
bool g_reference_valid = false;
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

extern "C" void firmware_init(std::uint32_t controller, std::uint32_t reference) {
  if (g_controller) g_controller->~Controller();
  g_type = controller < kControllerCount ? FirmwareController(controller) : kAdaptiveNn;
  g_reference = reference < kReferenceCount ? FirmwareReference(reference) : kWaypointPath;
  g_controller = construct_controller(g_type);
  ::new (g_plant.bytes) Plant(plant_params());
  backstep::ParamError reference_error;
  if (g_reference == kCircle) {
    ::new (g_circle.bytes) Circle(backstep::Vec2<S>::Zero(), kCircleRadius, kSpeed);  // valid constants
  } else {
    reference_error = Path::validate(kPath.points, kPathPoints);
    if (reference_error.ok()) ::new (g_path.bytes) Path(kPath.points, kPathPoints, Path::Interpolation::cubic);
  }
  g_reference_valid = reference_error.ok();
  g_state.setZero();
  g_torque_command.setZero();
  g_t_lap = S(0);
  g_controller->reset(g_state);
  g_stats = FirmwareStats{};
  g_stats.controller = g_controller->name();
  g_stats.reference = g_reference == kCircle ? "circle" : "waypoints";
  g_stats.path_error = reference_error.key;
}

extern "C" void controller_update(void) {
  // 1. sensors (here: the simulated robot's state)
  const backstep::PlantState<S> measured = g_state;
  // 2. reference and control
  if (!g_reference_valid) {  // nothing to follow: no torque, and the period is a fault
    g_torque_command.setZero();
    ++g_stats.faults;
    ++g_stats.periods;
    return;
  }
  // Both are final classes: direct calls.
  const backstep::ReferenceSample<S> ref =
      g_reference == kCircle ? g_circle.get().sample(g_t_lap) : g_path.get().sample(g_t_lap);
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
  if (g_t_lap >= lap_of(g_reference)) g_t_lap -= lap_of(g_reference);
}

extern "C" void control_step(void) {
  controller_update();
  robot_update();
}
