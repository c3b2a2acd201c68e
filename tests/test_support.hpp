// Shared test helpers: scalar lists, tolerances, a seeded RNG and the
// allocation guard (the counting operator new is support/allocation_counter.cpp,
// linked into every test).
#pragma once

#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif

#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <type_traits>

#include "backstep/types.hpp"
#include "support/allocation_counter.hpp"

namespace backstep::test {

using Scalars = ::testing::Types<double, float>;

/// Relative tolerance for results that should agree to round-off.
template <class Scalar>
constexpr double roundoff() {
  return std::is_same<Scalar, double>::value ? 1e-10 : 2e-4;
}

/// While alive: Eigen's allocator asserts and every global operator new is
/// counted. `allocations()` is the count since construction.
class NoAllocationScope {
 public:
  NoAllocationScope() : start_(allocation_count()) { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoAllocationScope() { Eigen::internal::set_is_malloc_allowed(true); }
  long allocations() const { return allocation_count() - start_; }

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
