// Heap allocations counted by the replaced global operator new
// (allocation_counter.cpp, linked into every test and benchmark binary).
#pragma once

namespace backstep::test {
/// Calls of any global operator new since the program started.
long allocation_count() noexcept;

/// Makes the compiler assume the memory at `p` is read here, so that an
/// allocation made only to be counted is not elided (C++14 lets a compiler
/// drop a new/delete pair whose memory is never used; Clang does at -O2).
inline void keep_alive(const void* p) noexcept { asm volatile("" : : "r"(p) : "memory"); }
}  // namespace backstep::test
