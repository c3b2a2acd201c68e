// Shared test helpers: scalar lists, tolerances, a seeded RNG and the
// allocation guard. Include from exactly one .cpp per test executable
// (it defines the replacement global operator new).
#pragma once

#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <type_traits>

#include "backstep/types.hpp"

namespace backstep::test {

using Scalars = ::testing::Types<double, float>;

/// Relative tolerance for results that should agree to round-off.
template <class Scalar>
constexpr double roundoff() {
  return std::is_same<Scalar, double>::value ? 1e-10 : 2e-4;
}

inline std::atomic<long>& allocation_count() {
  static std::atomic<long> n{0};
  return n;
}

/// While alive: Eigen's allocator asserts and every global operator new is
/// counted. `allocations()` is the count since construction.
class NoAllocationScope {
 public:
  NoAllocationScope() : start_(allocation_count().load()) { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoAllocationScope() { Eigen::internal::set_is_malloc_allowed(true); }
  long allocations() const { return allocation_count().load() - start_; }

 private:
  long start_;
};

class Rng {
 public:
  explicit Rng(unsigned seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }

 private:
  std::mt19937_64 gen_;
};

}  // namespace backstep::test

// Counting replacements of the global allocation functions.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  backstep::test::allocation_count().fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  backstep::test::allocation_count().fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
