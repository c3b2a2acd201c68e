// Cortex-M4F startup for the firmware example: vector table, reset handler
// (copy .data, zero .bss, enable the FPU, run constructors, main), the fault
// handler, and the few C library hooks the image needs. There is
// deliberately no _sbrk: if anything pulls in malloc, the link fails (and
// build.sh also checks the map file). main and SysTick_Handler are in
// target_main.cpp.
//
// FIRMWARE_BROKEN_NO_FPU builds the deliberately broken image of
// `make firmware-run`: the FPU is left disabled, so the first floating-point
// instruction raises a UsageFault (NOCP), which the run must report as a
// failure.
#include <cstddef>
#include <cstdint>
#include <new>

#include "semihosting.hpp"

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
void __libc_init_array(void);
int main(void);
void Reset_Handler(void);
void Fault_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void);
void fault_report(const std::uint32_t* frame, std::uint32_t exc_return);

// newlib's abort() raises SIGABRT, whose handler table is malloc'ed: replace it.
[[noreturn]] void abort(void) {
  semihosting::write("firmware: abort()\n");
  semihosting::exit(false);
}
[[noreturn]] void _exit(int) { abort(); }
int _kill(int, int) { return -1; }
int _getpid(void) { return 1; }
void __cxa_pure_virtual(void) { abort(); }
void _init(void) {}
void _fini(void) {}
}

// The controllers' virtual destructors reference operator delete; nothing is
// ever deleted (there is no heap), so these only trap.
void operator delete(void*) noexcept { abort(); }
void operator delete(void*, std::size_t) noexcept { abort(); }
void operator delete(void*, std::align_val_t) noexcept { abort(); }  // Eigen members make the classes over-aligned
void operator delete(void*, std::size_t, std::align_val_t) noexcept { abort(); }

namespace {
volatile std::uint32_t& reg(std::uint32_t address) { return *reinterpret_cast<volatile std::uint32_t*>(address); }
constexpr std::uint32_t kCpacr = 0xE000ED88u, kShcsr = 0xE000ED24u, kCfsr = 0xE000ED28u, kHfsr = 0xE000ED2Cu;

void append_hex(char*& p, std::uint32_t v) {
  for (int shift = 28; shift >= 0; shift -= 4) *p++ = "0123456789abcdef"[(v >> shift) & 0xfu];
}
void append(char*& p, const char* s) {
  while (*s) *p++ = *s++;
}
}  // namespace

extern "C" void Reset_Handler(void) {
  std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  reg(kShcsr) |= (1u << 16) | (1u << 17) | (1u << 18);  // MemManage, BusFault, UsageFault: their own vectors
#ifndef FIRMWARE_BROKEN_NO_FPU
  reg(kCpacr) |= (0xFu << 20);  // CP10, CP11: full access to the FPU
#endif
  __asm volatile("dsb\n isb");
  __libc_init_array();
  main();
  semihosting::exit(false);  // main never returns
}

// Every fault: report which, its status registers and the faulting PC, and
// end the run with a failure (no FPU instruction here: this must work with
// the FPU off). Naked: pick the stack the exception frame is on.
extern "C" __attribute__((naked)) void Fault_Handler(void) {
  __asm volatile(
      "tst lr, #4\n"
      "ite eq\n"
      "mrseq r0, msp\n"
      "mrsne r0, psp\n"
      "mov r1, lr\n"
      "b fault_report\n");
}

extern "C" void fault_report(const std::uint32_t* frame, std::uint32_t exc_return) {
  std::uint32_t ipsr;
  __asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  static const char* const names[] = {"?", "?", "NMI", "HardFault", "MemManage", "BusFault", "UsageFault"};
  const std::uint32_t cfsr = reg(kCfsr);
  char line[160];
  char* p = line;
  append(p, "firmware: FAULT ");
  append(p, (ipsr & 0x1ffu) < 7 ? names[ipsr & 0x1ffu] : "unexpected exception");
  append(p, " CFSR=0x");
  append_hex(p, cfsr);
  append(p, " HFSR=0x");
  append_hex(p, reg(kHfsr));
  append(p, " PC=0x");
  append_hex(p, frame[6]);
  append(p, " EXC_RETURN=0x");
  append_hex(p, exc_return);
  if (cfsr & (1u << 19)) append(p, " (NOCP: coprocessor access with the FPU disabled)");
  *p++ = '\n';
  *p = '\0';
  semihosting::write(line);
  semihosting::exit(false);
}

extern "C" void Default_Handler(void) {
  semihosting::write("firmware: unexpected interrupt\n");
  semihosting::exit(false);
}

using Handler = void (*)(void);
extern "C" __attribute__((section(".isr_vector"), used)) const Handler g_vectors[16] = {
    reinterpret_cast<Handler>(&_estack),  // initial stack pointer
    Reset_Handler,
    Default_Handler,  // NMI
    Fault_Handler,    // HardFault
    Fault_Handler,    // MemManage
    Fault_Handler,    // BusFault
    Fault_Handler,    // UsageFault
    nullptr, nullptr, nullptr, nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    SysTick_Handler,
};
