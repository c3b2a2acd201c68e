// Host test of the firmware source (built with -fno-exceptions -fno-rtti):
// the timer ISR becomes a loop. Checks no fault, finite bounded torque,
// gains adapted within the tuner's bounds and a settled tracking error.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "firmware.hpp"

int main(int argc, char** argv) {
  const long periods = argc > 1 ? std::atol(argv[1]) : 12000;  // 120 s
  firmware_init();
  for (long k = 0; k < periods; ++k) control_step();
  const FirmwareStats& s = g_stats;
  std::printf("firmware host run: %lu periods, faults %lu, plant faults %lu, last error %.4f m, "
              "max error after 30 s %.4f m, gains [%.3f %.3f %.3f], torque [%.3f %.3f]\n",
              (unsigned long)s.periods, (unsigned long)s.faults, (unsigned long)s.plant_faults, double(s.last_error),
              double(s.max_error_after_3000), double(s.gains[0]), double(s.gains[1]), double(s.gains[2]),
              double(s.torque[0]), double(s.torque[1]));
  bool ok = s.faults == 0 && s.plant_faults == 0 && std::isfinite(s.max_error_after_3000) &&
            s.max_error_after_3000 < 0.1f && std::isfinite(s.torque[0]) && std::isfinite(s.torque[1]) &&
            std::fabs(s.torque[0]) <= 10.f && std::fabs(s.torque[1]) <= 10.f;
  for (int i = 0; i < 3; ++i) ok = ok && std::isfinite(s.gains[i]);
  ok = ok && s.gains[1] >= 1.f && s.gains[1] <= 400.f && s.gains[2] >= 0.5f && s.gains[2] <= 80.f;
  std::printf("%s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
