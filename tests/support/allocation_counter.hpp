// Heap allocations counted by the replaced global operator new
// (allocation_counter.cpp, linked into every test and benchmark binary).
#pragma once

namespace backstep::test {
/// Calls of any global operator new since the program started.
long allocation_count() noexcept;
}  // namespace backstep::test
