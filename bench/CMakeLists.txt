# Benchmarks (make bench / bench-native / bench-instr; see bench/README.md).
# Needs Google Benchmark (Debian: libbenchmark-dev). Header-only core only:
# no yaml-cpp, no CLI.
find_package(benchmark REQUIRED)

# The counting global operator new, shared by both binaries.
add_library(backstep_alloc_counter OBJECT alloc_counter.cpp)
target_link_libraries(backstep_alloc_counter PRIVATE backstep_warnings)

add_executable(backstep_bench backstep_bench.cpp $<TARGET_OBJECTS:backstep_alloc_counter>)
target_link_libraries(backstep_bench PRIVATE backstep::core benchmark::benchmark backstep_warnings)

# callgrind driver: runs N control steps after a warm-up, with collection
# switched on only around the measured loop (valgrind/callgrind.h macros are
# no-ops outside valgrind).
add_executable(backstep_instr instr_driver.cpp $<TARGET_OBJECTS:backstep_alloc_counter>)
target_link_libraries(backstep_instr PRIVATE backstep::core backstep_warnings)
