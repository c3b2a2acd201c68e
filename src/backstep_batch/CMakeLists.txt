# The batched simulator (backstep_batch): the driver, built with the
# project's flags like the scalar core it calls, and the SIMD kernel, the
# same kernel.cpp built once per instruction set and chosen at run time
# (batch_simulation.cpp, __builtin_cpu_supports). Needs only the core.
#
# Every kernel unit: -ffp-contract=off (no fused multiply-add: the scalar
# SSE2 core has none, and a lane must round as it does), -fno-math-errno
# (√ inline; it changes no value).
#
# Lanes per block: one register of doubles per lane vector (SSE2 2, AVX2 4,
# AVX-512 8). Wider blocks spill: the loop's state is a few hundred lane
# vectors, and at 32 lanes (4 AVX-512 registers each) most of the time went
# to moving them through the stack. Measured on the circular scenario, ns
# per robot-period, fixed / adaptive-nn, AVX-512: 8 lanes 98 / 137, 16 lanes
# 138 / 316, 32 lanes 163 / 363; AVX2: 4 lanes 117 / 175, 8 lanes 207 / 437.
set(BACKSTEP_BATCH_LANES_sse2 2 CACHE STRING "Runs per block of the SSE2 (baseline) batch kernel")
set(BACKSTEP_BATCH_LANES_avx2 4 CACHE STRING "Runs per block of the AVX2 batch kernel")
set(BACKSTEP_BATCH_LANES_avx512 8 CACHE STRING "Runs per block of the AVX-512 batch kernel")

set(BACKSTEP_BATCH_KERNEL_FLAGS -ffp-contract=off -fno-math-errno -Wno-psabi)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(BACKSTEP_BATCH_ISAS sse2 avx2 avx512)
  set(BACKSTEP_BATCH_FLAGS_sse2 -mno-avx)
  set(BACKSTEP_BATCH_FLAGS_avx2 -mavx2 -mno-fma -mno-avx512f)
  set(BACKSTEP_BATCH_FLAGS_avx512 -mavx512f -mno-fma)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  # ARM64 (make test-arm64): `neon`, Advanced SIMD with float64x2_t lanes
  # (lanes.hpp and lanes_neon.hpp), and `baseline`, the same source without
  # SIMD (+nosimd: the lanes one after another in the FP registers) for a
  # processor without Advanced SIMD. Chosen at run time from AT_HWCAP.
  set(BACKSTEP_BATCH_ISAS baseline neon)
  set(BACKSTEP_BATCH_LANES_baseline 2 CACHE STRING "Runs per block of the ARM64 batch kernel without SIMD")
  set(BACKSTEP_BATCH_LANES_neon 2 CACHE STRING "Runs per block of the NEON batch kernel")
  set(BACKSTEP_BATCH_FLAGS_baseline -march=armv8-a+nosimd)
  set(BACKSTEP_BATCH_FLAGS_neon -march=armv8-a+simd)
else()
  set(BACKSTEP_BATCH_ISAS sse2)  # the baseline kernel, under the same name
  set(BACKSTEP_BATCH_FLAGS_sse2)
endif()

set(BACKSTEP_BATCH_KERNELS)
foreach(isa ${BACKSTEP_BATCH_ISAS})
  add_library(backstep_batch_kernel_${isa} OBJECT kernel.cpp)
  target_compile_definitions(backstep_batch_kernel_${isa} PRIVATE
    BACKSTEP_BATCH_NS=isa_${isa} BACKSTEP_BATCH_ENTRY=kernel_${isa} BACKSTEP_BATCH_NAME="${isa}"
    BACKSTEP_BATCH_LANES=${BACKSTEP_BATCH_LANES_${isa}})
  target_compile_options(backstep_batch_kernel_${isa} PRIVATE ${BACKSTEP_BATCH_KERNEL_FLAGS}
                         ${BACKSTEP_BATCH_FLAGS_${isa}})
  target_link_libraries(backstep_batch_kernel_${isa} PRIVATE backstep_warnings)
  set_target_properties(backstep_batch_kernel_${isa} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  list(APPEND BACKSTEP_BATCH_KERNELS $<TARGET_OBJECTS:backstep_batch_kernel_${isa}>)
endforeach()

add_library(backstep_batch STATIC batch_simulation.cpp ${BACKSTEP_BATCH_KERNELS})
add_library(backstep::batch ALIAS backstep_batch)
set_target_properties(backstep_batch PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(backstep_batch PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/..>)
target_link_libraries(backstep_batch PUBLIC backstep::core PRIVATE backstep_warnings)
