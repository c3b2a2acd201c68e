// ARM semihosting (the debugger's, here QEMU's, console and exit): the
// image's only output channel. `bkpt 0xab` with the operation in r0 and its
// argument in r1 (ARM's "Semihosting for AArch32 and AArch64", v2).
#pragma once

#include <cstdint>

namespace semihosting {

inline std::uint32_t call(std::uint32_t op, const void* arg) noexcept {
  register std::uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt #0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/// SYS_WRITE0: a NUL-terminated string to the console.
inline void write(const char* s) noexcept { call(0x04, s); }

/// SYS_EXIT: ADP_Stopped_ApplicationExit (QEMU exits 0) or
/// ADP_Stopped_RunTimeErrorUnknown (QEMU exits 1). On AArch32 the reason
/// itself is the argument.
[[noreturn]] inline void exit(bool success) noexcept {
  call(0x18, reinterpret_cast<const void*>(std::uintptr_t(success ? 0x20026u : 0x20023u)));
  for (;;) {
  }
}

}  // namespace semihosting
