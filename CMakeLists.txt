cmake_minimum_required(VERSION 3.20)
project(backstep VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Real-time adaptive back-stepping control for differential-drive robots")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BACKSTEP_WERROR "Treat warnings as errors" OFF)
option(BACKSTEP_BUILD_TESTS "Build the tests" ON)
option(BACKSTEP_BUILD_CLI "Build the configuration library and the CLI (needs yaml-cpp, CLI11)" ON)
option(BACKSTEP_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" OFF)
option(BACKSTEP_BUILD_EXAMPLES "Build examples/ (the soak run, the host build of the firmware) and their ctest entries" ON)
option(BACKSTEP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BACKSTEP_UNITY_BUILD "Compile the tests (and the Python extension) in unity groups: a third of the build time" ON)
option(BACKSTEP_CCACHE "Compile through ccache when it is installed" ON)

# ccache: every build tree (build/, build-python/, build-sanitize/, ...) of
# the same sources shares one cache, so a second tree with the same flags
# compiles almost nothing. CCACHE_DIR chooses the cache (.ci/run uses one
# inside the clone, so CI always starts cold).
if(BACKSTEP_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(BACKSTEP_CCACHE_PROGRAM ccache)
  if(BACKSTEP_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${BACKSTEP_CCACHE_PROGRAM})
  endif()
endif()

include(GNUInstallDirs)

# Warnings for our own targets only (never for consumers of the INTERFACE target).
add_library(backstep_warnings INTERFACE)
# -Wno-gnu-zero-variadic-macro-arguments: Clang's -Wpedantic flags
# GoogleTest's own TYPED_TEST_SUITE(Suite, Types), whose optional name
# generator is a variadic macro argument left empty.
target_compile_options(backstep_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion-null
                       $<$<CXX_COMPILER_ID:Clang>:-Wno-gnu-zero-variadic-macro-arguments>
                       $<$<BOOL:${BACKSTEP_WERROR}>:-Werror>)
if(BACKSTEP_SANITIZE)
  target_compile_options(backstep_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(backstep_warnings INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# The real-time core: header-only, needs only Eigen.
add_library(backstep_core INTERFACE)
add_library(backstep::core ALIAS backstep_core)
set_target_properties(backstep_core PROPERTIES EXPORT_NAME core)
target_include_directories(backstep_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(backstep_core INTERFACE Eigen3::Eigen)
target_compile_features(backstep_core INTERFACE cxx_std_17)
# ARM64 has fused multiply-add in its base instruction set: GCC contracts
# a * b + c into it (its default for C++ is -ffp-contract=fast) and Eigen's
# NEON products call it wherever __ARM_FEATURE_FMA is defined. The x86-64
# baseline the results were made on has none, and the batch kernel's lanes
# round as the scalar core does only without it; so the project's own ARM64
# builds round each product and sum apart, as x86-64 does (make test-arm64).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  target_compile_options(backstep_core INTERFACE "$<BUILD_INTERFACE:-ffp-contract=off;-U__ARM_FEATURE_FMA>")
endif()

install(TARGETS backstep_core EXPORT backstepTargets)
install(DIRECTORY include/backstep DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The batched simulator (SIMD across runs; the Python simulate_batch and its tests use it).
add_subdirectory(src/backstep_batch)

if(BACKSTEP_BUILD_CLI)
  add_subdirectory(src)
endif()

# The Python extension backstep._core (pyproject.toml turns it on; needs the CLI's libraries).
if(BACKSTEP_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

# The counting global operator new that every test and benchmark binary links.
if(BACKSTEP_BUILD_TESTS OR BACKSTEP_BUILD_BENCH)
  add_library(backstep_allocation_counter OBJECT tests/support/allocation_counter.cpp)
  target_include_directories(backstep_allocation_counter INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(backstep_allocation_counter PRIVATE backstep_warnings)
endif()

if(BACKSTEP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# So the examples cannot rot: built with the tree, their tests in ctest.
if(BACKSTEP_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(BACKSTEP_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

# The exported package: find_package(backstep CONFIG REQUIRED) gives backstep::core
# (and backstep::config when it was built).
include(CMakePackageConfigHelpers)
set(BACKSTEP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/backstep)
install(EXPORT backstepTargets NAMESPACE backstep:: DESTINATION ${BACKSTEP_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/backstepConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/backstepConfig.cmake INSTALL_DESTINATION ${BACKSTEP_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/backstepConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/backstepConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/backstepConfigVersion.cmake
  DESTINATION ${BACKSTEP_INSTALL_CMAKEDIR})
