// Host test of the firmware source (built with -fno-exceptions -fno-rtti):
// the timer ISR becomes a loop. Runs the 120 s scenario with each of the five
// controllers on each reference (the circle, the waypoint path) and prints
// the same summary as the target image
// (target_main.cpp); firmware_stats_ok() holds the claims checked.
// Usage: firmware_host [PERIODS]   (default: the scenario's 12 000)
#include <cstdio>
#include <cstdlib>

#include "firmware.hpp"
#include "firmware_report.hpp"

int main(int argc, char** argv) {
  const long arg = argc > 1 ? std::atol(argv[1]) : long(kScenarioPeriods);
  const std::uint32_t periods = arg > 0 ? std::uint32_t(arg) : kScenarioPeriods;
  bool ok = true;
  for (std::uint32_t run = 0; run < kReferenceCount * kControllerCount; ++run) {
    firmware_init(run % kControllerCount, run / kControllerCount);
    for (std::uint32_t k = 0; k < periods; ++k) control_step();
    const bool pass = firmware_stats_ok(g_stats, periods);
    char line[320];
    LineWriter summary(line, sizeof line);
    format_summary(g_stats, summary);
    std::printf("%s: %s\n", summary.c_str(), pass ? "ok" : "FAIL");
    LineWriter bits(line, sizeof line);
    format_bits(g_stats, bits);
    std::printf("%s\n", bits.c_str());
    ok = ok && pass;
  }
  std::printf("%s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}
