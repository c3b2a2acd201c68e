// The firmware image's main (Cortex-M4F, run by `make firmware-run` in
// QEMU): the 120 s scenario with each of the five controllers on each
// reference (the circle, the waypoint path), one run after the other, each
// period from the SysTick interrupt at 100 Hz as on a
// board, and the same summary as the host build (host_main.cpp) on the
// semihosting console.
//
// Measured on the target, per controller:
//   - cost: SysTick (the 168 MHz core clock) read before and after
//     controller_update() and robot_update() in the ISR; under QEMU's
//     -icount shift=0 one instruction is one nanosecond of virtual time, so
//     ticks × 1e9 / 168e6 is the instruction count (firmware_run.py converts);
//   - stack: the stack is painted with a pattern after firmware_init(), and
//     after the run the lowest overwritten word is the high-water mark; its
//     distance below main's stack pointer (main waits in WFI at a constant
//     depth) is the ISR's worst depth, exception frame included.
#include <algorithm>
#include <cstdint>

#include "firmware.hpp"
#include "firmware_report.hpp"
#include "semihosting.hpp"

extern "C" std::uint32_t _sstack, _estack;  // cortex_m4.ld: the stack region
extern "C" void SysTick_Handler(void);

namespace {

volatile std::uint32_t& reg(std::uint32_t address) { return *reinterpret_cast<volatile std::uint32_t*>(address); }
constexpr std::uint32_t kSystCsr = 0xE000E010u, kSystRvr = 0xE000E014u, kSystCvr = 0xE000E018u;
constexpr std::uint32_t kCoreClockHz = 168000000u;  // an STM32F405 at full speed (QEMU's netduinoplus2)
constexpr std::uint32_t kControlRateHz = 100u;
constexpr std::uint32_t kReload = kCoreClockHz / kControlRateHz - 1u;
constexpr std::uint32_t kPaint = 0xC0DEFACEu;

// Ticks of every period, for the median: 47 KiB, in the probe region
// (cortex_m4.ld), outside the firmware's own RAM.
__attribute__((section(".probe"))) std::uint16_t g_step_ticks[kScenarioPeriods];
__attribute__((section(".probe"))) std::uint16_t g_plant_ticks[kScenarioPeriods];
volatile std::uint32_t g_period = 0;

std::uint32_t ticks_between(std::uint32_t from, std::uint32_t to) {  // SysTick counts down, then reloads
  return from >= to ? from - to : from + (kReload + 1u) - to;
}
std::uint16_t clamp16(std::uint32_t v) { return v > 0xffffu ? std::uint16_t(0xffffu) : std::uint16_t(v); }

std::uint32_t* stack_pointer() {
  std::uint32_t* sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

// Everything below this frame (less a margin) is unused while no ISR runs.
__attribute__((noinline)) void paint_stack() {
  std::uint32_t* const below = stack_pointer() - 16;
  for (std::uint32_t* w = &_sstack; w < below; ++w) *w = kPaint;
}

const std::uint32_t* stack_high_water() {
  const std::uint32_t* w = &_sstack;
  while (w < &_estack && *w == kPaint) ++w;
  return w;
}

struct Spread {
  std::uint32_t median, max;
};
Spread spread(std::uint16_t* ticks, std::uint32_t n) {
  std::uint16_t* mid = ticks + n / 2;
  std::nth_element(ticks, mid, ticks + n);
  return {*mid, *std::max_element(ticks, ticks + n)};
}

void print(const LineWriter& w) {
  semihosting::write(w.c_str());
  semihosting::write("\n");
}

}  // namespace

extern "C" void SysTick_Handler(void) {
  const std::uint32_t k = g_period;
  if (k >= kScenarioPeriods) return;  // main stops the timer
  const std::uint32_t t0 = reg(kSystCvr);
  controller_update();
  const std::uint32_t t1 = reg(kSystCvr);
  robot_update();
  const std::uint32_t t2 = reg(kSystCvr);
  g_step_ticks[k] = clamp16(ticks_between(t0, t1));
  g_plant_ticks[k] = clamp16(ticks_between(t1, t2));
  g_period = k + 1;
}

extern "C" int main(void) {
  bool ok = true;
  char line[320];
  for (std::uint32_t run = 0; run < kReferenceCount * kControllerCount; ++run) {
    firmware_init(run % kControllerCount, run / kControllerCount);
    g_period = 0;
    const std::uint32_t* const main_sp = stack_pointer();
    paint_stack();
    reg(kSystRvr) = kReload;
    reg(kSystCvr) = 0;
    reg(kSystCsr) = 0x7u;  // processor clock, interrupt, enable
    while (g_period < kScenarioPeriods) __asm volatile("wfi");
    reg(kSystCsr) = 0;
    const std::uint32_t* const high_water = stack_high_water();
    const bool overflow = high_water == &_sstack;  // no painted word left: the stack may have overflowed

    const bool pass = firmware_stats_ok(g_stats, kScenarioPeriods) && !overflow;
    LineWriter summary(line, sizeof line);
    format_summary(g_stats, summary);
    summary.text(pass ? ": ok" : ": FAIL");
    print(summary);
    LineWriter bits(line, sizeof line);
    format_bits(g_stats, bits);
    print(bits);
    const Spread step = spread(g_step_ticks, kScenarioPeriods), plant = spread(g_plant_ticks, kScenarioPeriods);
    LineWriter cost(line, sizeof line);
    cost.text("firmware-cost ").text(g_stats.reference).text("/").text(g_stats.controller);
    cost.text(" step_ticks_median ").uint(step.median);
    cost.text(" step_ticks_max ").uint(step.max).text(" plant_ticks_median ").uint(plant.median);
    cost.text(" plant_ticks_max ").uint(plant.max).text(" isr_stack_bytes ");
    cost.uint(std::uint32_t(main_sp - high_water) * 4u).text(" stack_high_water_bytes ");
    cost.uint(std::uint32_t(&_estack - high_water) * 4u).text(" stack_size_bytes ");
    cost.uint(std::uint32_t(&_estack - &_sstack) * 4u);
    print(cost);
    ok = ok && pass;
  }
  semihosting::write(ok ? "PASS\n" : "FAIL\n");
  semihosting::exit(ok);
}
