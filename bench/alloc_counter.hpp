// Heap allocations counted by the replaced global operator new (alloc_counter.cpp).
#pragma once

namespace backstep_bench {
/// Number of calls of any global operator new since the program started.
unsigned long long allocation_count() noexcept;
}  // namespace backstep_bench
