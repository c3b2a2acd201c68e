// Included before anything else in every test translation unit (the test
// target's `-include`): Eigen's checks stay on in every build type.
//
// Eigen reports through eigen_assert, which NDEBUG compiles out, and its
// malloc guard (EIGEN_RUNTIME_NO_MALLOC with set_is_malloc_allowed(false))
// reports through it too: without this a Release test could allocate inside
// a "no allocation" scope and pass. With unity builds the first file of a
// batch would otherwise decide Eigen's configuration for all of them.
#pragma once

#include <cstdio>
#include <cstdlib>

#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif

namespace backstep_test_support {
[[noreturn]] inline void eigen_assert_failed(const char* cond, const char* file, int line) {
  std::fprintf(stderr, "eigen_assert failed: %s at %s:%d\n", cond, file, line);
  std::abort();
}
}  // namespace backstep_test_support

#ifndef eigen_assert
#define eigen_assert(x)                                                               \
  do {                                                                                \
    if (!(x)) ::backstep_test_support::eigen_assert_failed(#x, __FILE__, __LINE__); \
  } while (false)
#endif
