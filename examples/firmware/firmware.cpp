// A firmware-style control loop: the adaptive-nn controller in float, built
// without exceptions, RTTI or heap, stepped at a fixed rate by a timer
// interrupt (`control_step()`, called from SysTick_Handler in startup.cpp,
// or from a loop in host_main.cpp for the host test).
//
// Storage: every object lives in static, suitably aligned buffers and is
// constructed once by `firmware_init()` (placement new, never destroyed),
// so there is no static-initialisation order, no atexit registration and no
// allocator. The core's constructors validate their parameters; without
// exceptions an invalid set aborts (backstep::throw_if_invalid), which is a
// programming error caught by the host test.
//
// The network: randomly initialised (DirectModelParams::seed) and trained
// online; for its first `warmup_periods` periods the gain tuner holds the
// gains. Chosen over a pre-trained weights header because it needs no
// generated artifact that can drift from the library, and because
// identification.hpp (the offline trainer) uses std::vector: it stays a host
// tool. The reference is backstep::CircularTrajectory (trajectory.hpp is
// included; its std::vector-based WaypointTrajectory is never instantiated).
//
// The "robot" is a simulated plant (backstep::Plant with the
// circular_mismatch scenario's friction, disturbance and +30 % masses), a
// stand-in for the sensor read and the motor write of a real board.
#include "firmware.hpp"

#include <new>

#include "backstep/adaptive_controller.hpp"
#include "backstep/direct_model.hpp"
#include "backstep/plant.hpp"
#include "backstep/trajectory.hpp"

namespace {

using S = float;
using Controller = backstep::AdaptiveBacksteppingController<S, backstep::DirectModel<S>>;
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

StaticStorage<Controller> g_controller;
StaticStorage<Plant> g_plant;
StaticStorage<Circle> g_circle;
backstep::PlantState<S> g_state;
S g_t_lap = S(0);  // time within the current lap: float time would lose resolution over hours

backstep::AdaptiveParams<S> controller_params() noexcept {
  backstep::AdaptiveParams<S> p;  // the library's defaults (the circular scenario)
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

}  // namespace

FirmwareStats g_stats;

extern "C" void firmware_init(void) {
  ::new (g_controller.bytes) Controller(controller_params(), backstep::DirectModel<S>(), "adaptive-nn");
  ::new (g_plant.bytes) Plant(plant_params());
  ::new (g_circle.bytes) Circle(backstep::Vec2<S>::Zero(), kRadius, kSpeed);
  g_state.setZero();
  g_t_lap = S(0);
  g_controller.get().reset(g_state);
  g_stats = FirmwareStats{};
}

extern "C" void control_step(void) {
  // 1. sensors (here: the simulated robot's state)
  const backstep::PlantState<S> measured = g_state;
  // 2. reference and control
  const backstep::ReferenceSample<S> ref = g_circle.get().sample(g_t_lap);
  backstep::ControlOutput<S> out;
  const backstep::Status s = g_controller.get().step(ref, measured, kPeriod, out);
  if (backstep::is_fault(s)) ++g_stats.faults;
  // 3. actuators (here: integrate the simulated robot over the period)
  if (backstep::is_fault(g_plant.get().step(g_state, out.torque, g_t_lap, kPeriod, kSubsteps))) ++g_stats.plant_faults;
  // bookkeeping
  g_t_lap += kPeriod;
  if (g_t_lap >= kLap) g_t_lap -= kLap;
  const float ep = out.error.template head<2>().norm();
  ++g_stats.periods;
  if (g_stats.periods > 3000 && ep > g_stats.max_error_after_3000) g_stats.max_error_after_3000 = ep;
  g_stats.last_error = ep;
  g_stats.torque[0] = out.torque[0];
  g_stats.torque[1] = out.torque[1];
  const backstep::Vec3<S>& k = g_controller.get().tuner().gain_vector();
  for (int i = 0; i < 3; ++i) g_stats.gains[i] = k[i];
}
