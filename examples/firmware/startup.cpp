// Cortex-M4F startup for the firmware example: vector table, reset handler
// (copy .data, zero .bss, enable the FPU, run constructors, main), the
// SysTick ISR that calls control_step() at 100 Hz, and the few C library
// hooks the image needs. There is deliberately no _sbrk: if anything pulls
// in malloc, the link fails (and build.sh also checks the map file).
#include <cstddef>
#include <cstdint>
#include <new>

#include "firmware.hpp"

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
void __libc_init_array(void);
int main(void);
void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void);

// newlib's abort() raises SIGABRT, whose handler table is malloc'ed: replace it.
[[noreturn]] void abort(void) {
  for (;;) __asm volatile("bkpt #0");
}
[[noreturn]] void _exit(int) { abort(); }
int _kill(int, int) { return -1; }
int _getpid(void) { return 1; }
void __cxa_pure_virtual(void) { abort(); }
void _init(void) {}
void _fini(void) {}
}

// The controller's virtual destructor references operator delete; nothing is
// ever deleted (there is no heap), so these only trap.
void operator delete(void*) noexcept { abort(); }
void operator delete(void*, std::size_t) noexcept { abort(); }
void operator delete(void*, std::align_val_t) noexcept { abort(); }  // Eigen members make the classes over-aligned
void operator delete(void*, std::size_t, std::align_val_t) noexcept { abort(); }

namespace {
volatile std::uint32_t* const SCB_CPACR = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
volatile std::uint32_t* const SYST_CSR = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t* const SYST_RVR = reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t* const SYST_CVR = reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);
constexpr std::uint32_t kCoreClockHz = 168000000u;  // e.g. an STM32F4 at full speed
constexpr std::uint32_t kControlRateHz = 100u;
}  // namespace

extern "C" void Reset_Handler(void) {
  std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  *SCB_CPACR |= (0xFu << 20);  // CP10, CP11: full access to the FPU
  __asm volatile("dsb\n isb");
  __libc_init_array();
  main();
  for (;;) {
  }
}

extern "C" void Default_Handler(void) {
  for (;;) {
  }
}

extern "C" void SysTick_Handler(void) { control_step(); }

extern "C" int main(void) {
  firmware_init();
  *SYST_RVR = kCoreClockHz / kControlRateHz - 1u;
  *SYST_CVR = 0;
  *SYST_CSR = 0x7u;  // processor clock, interrupt, enable
  for (;;) __asm volatile("wfi");
}

using Handler = void (*)(void);
extern "C" __attribute__((section(".isr_vector"), used)) const Handler g_vectors[16] = {
    reinterpret_cast<Handler>(&_estack),  // initial stack pointer
    Reset_Handler,
    Default_Handler,  // NMI
    Default_Handler,  // HardFault
    Default_Handler,  // MemManage
    Default_Handler,  // BusFault
    Default_Handler,  // UsageFault
    nullptr, nullptr, nullptr, nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    SysTick_Handler,
};
