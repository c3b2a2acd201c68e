# The drivers that make bench-instr-arm64 counts instructions of under QEMU
# (bench/instr_qemu.py): the project's backstep_instr (bench/instr_driver.cpp:
# Controller::step and Simulation::step) and backstep_batch_instr
# (bench/batch_instr_driver.cpp: the batch kernel per robot-period), built
# against the library alone: no Google Benchmark, no yaml-cpp, no tests.
# Configured once with cmake/aarch64-linux-gnu.cmake and once for the host,
# so that both run under the same counter (qemu-aarch64, qemu-x86_64).
cmake_minimum_required(VERSION 3.20)
project(backstep_qemu_instr LANGUAGES CXX)

set(BACKSTEP_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(BACKSTEP_BUILD_CLI OFF CACHE BOOL "" FORCE)
set(BACKSTEP_BUILD_EXAMPLES OFF CACHE BOOL "" FORCE)
set(BACKSTEP_BUILD_BENCH OFF CACHE BOOL "" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. backstep)

# instr_driver.cpp marks its loop for callgrind; QEMU's counter takes the whole
# process (N2 − N1 cancels the rest), so the marks are empty here, and the cross
# build needs no valgrind headers.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/stub/valgrind/callgrind.h
     "#pragma once\n#define CALLGRIND_START_INSTRUMENTATION\n#define CALLGRIND_STOP_INSTRUMENTATION\n")

set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_executable(backstep_instr ${root}/bench/instr_driver.cpp ${root}/tests/support/allocation_counter.cpp)
target_include_directories(backstep_instr PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/stub ${root}/tests ${root}/bench)
target_link_libraries(backstep_instr PRIVATE backstep::core backstep_warnings)

add_executable(backstep_batch_instr ${root}/bench/batch_instr_driver.cpp)
target_include_directories(backstep_batch_instr PRIVATE ${root}/src)
target_link_libraries(backstep_batch_instr PRIVATE backstep::core backstep::batch backstep_warnings)
