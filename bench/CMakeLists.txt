# Benchmarks (make bench / bench-native / bench-instr; see bench/README.md).
# Needs Google Benchmark (Debian: libbenchmark-dev). Header-only core only:
# no yaml-cpp, no CLI.
find_package(benchmark REQUIRED)

# Both binaries link the counting global operator new (tests/support/).
add_executable(backstep_bench backstep_bench.cpp)
target_link_libraries(backstep_bench PRIVATE backstep::core backstep_allocation_counter benchmark::benchmark
                      backstep_warnings)
# A solve of the real-time NMPC (include/backstep/nmpc.hpp), the solves of a closed loop replayed.
add_executable(backstep_nmpc_bench nmpc_bench.cpp)
target_link_libraries(backstep_nmpc_bench PRIVATE backstep::core backstep_allocation_counter benchmark::benchmark
                      backstep_warnings)

# callgrind driver: runs N control steps after a warm-up, with collection
# switched on only around the measured loop (valgrind/callgrind.h macros are
# no-ops outside valgrind).
add_executable(backstep_instr instr_driver.cpp)
target_link_libraries(backstep_instr PRIVATE backstep::core backstep_allocation_counter backstep_warnings)
