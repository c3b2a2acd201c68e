// The firmware example's entry points (see firmware.cpp).
#pragma once

#include <cstdint>

struct FirmwareStats {
  std::uint32_t periods = 0;
  std::uint32_t faults = 0;        ///< controller steps that returned a fault
  std::uint32_t plant_faults = 0;  ///< simulated-robot steps that failed
  float last_error = 0;            ///< position error of the last period [m]
  float max_error_after_3000 = 0;  ///< max position error after the first 30 s [m]
  float torque[2] = {0, 0};        ///< last [τ_R, τ_L] [N m]
  float gains[3] = {0, 0, 0};      ///< last [K_x, K_y, K_θ]
};

extern FirmwareStats g_stats;

extern "C" void firmware_init(void);  ///< construct everything in static storage (startup)
extern "C" void control_step(void);   ///< one 10 ms period (timer ISR)
