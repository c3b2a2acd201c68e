# libFuzzer harnesses (clang): configure standalone with
#   cmake -S tests/fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
# (`make fuzz` does this and runs them; see run.sh).
cmake_minimum_required(VERSION 3.20)
project(backstep_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzers need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
get_filename_component(BACKSTEP_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)

set(FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

add_executable(fuzz_controller fuzz_controller.cpp)
add_executable(fuzz_config fuzz_config.cpp ${BACKSTEP_ROOT}/src/backstep_io/config_loader.cpp)
target_link_libraries(fuzz_config PRIVATE yaml-cpp)
foreach(t fuzz_controller fuzz_config)
  target_include_directories(${t} PRIVATE ${BACKSTEP_ROOT}/include ${BACKSTEP_ROOT}/src)
  target_link_libraries(${t} PRIVATE Eigen3::Eigen)
  target_compile_options(${t} PRIVATE ${FUZZ_FLAGS} -Wall -Wextra)
  target_link_options(${t} PRIVATE ${FUZZ_FLAGS})
endforeach()
