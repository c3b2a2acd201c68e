// The firmware example's entry points (see firmware.cpp).
#pragma once

#include <cstdint>

/// The controllers the firmware can run (the library's five, in float).
enum FirmwareController : std::uint32_t {
  kFixed,
  kAdaptiveExact,
  kAdaptiveNn,
  kComputedTorque,
  kNnComputedTorque,
  kControllerCount
};

/// The references the firmware can follow: the circle of the circular
/// scenario (CircularTrajectory) and a waypoint path (FixedWaypointTrajectory).
enum FirmwareReference : std::uint32_t { kCircle, kWaypointPath, kReferenceCount };

struct FirmwareStats {
  const char* controller = "";     ///< the controller's name() ("adaptive-nn", ...)
  const char* reference = "";      ///< "circle" or "waypoints"
  std::uint32_t periods = 0;
  std::uint32_t faults = 0;        ///< controller steps that returned a fault
  std::uint32_t plant_faults = 0;  ///< simulated-robot steps that failed
  float last_error = 0;            ///< position error of the last period [m]
  float max_error_after_3000 = 0;  ///< max position error after the first 30 s [m]
  float max_abs_torque = 0;        ///< max |τ| over the run [N m]
  float torque[2] = {0, 0};        ///< last [τ_R, τ_L] [N m]
  float gains[3] = {0, 0, 0};      ///< last [K_x, K_y, K_θ]
  const char* path_error = nullptr;  ///< the key of the waypoint path's invalid parameter, if any
};

extern FirmwareStats g_stats;

/// The 120 s scenario of the firmware test (each reference, firmware.cpp): 12 000 periods of 10 ms.
constexpr std::uint32_t kScenarioPeriods = 12000;

/// Construct everything for `controller` following `reference` in static
/// storage (start-up, or between two runs: the previous controller is
/// destroyed first). An out-of-range value selects adaptive-nn, the waypoint path.
extern "C" void firmware_init(std::uint32_t controller, std::uint32_t reference);
/// One 10 ms period (the timer ISR): controller_update() then robot_update().
extern "C" void control_step(void);
/// The firmware's own work: read the sensors, sample the reference, run
/// the controller, hold the torque command for the actuators.
extern "C" void controller_update(void);
/// The stand-in for the real robot: the simulated plant moves over the
/// period under the held torque command (on a board: the motors' write).
extern "C" void robot_update(void);
