# The soak run and the host build of the firmware example. Standalone
# (`cmake -S examples -B build-soak`, as `make soak` does) or, once the
# top-level CMakeLists.txt adds `add_subdirectory(examples)`, part of the tree.
cmake_minimum_required(VERSION 3.20)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(backstep_examples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  enable_testing()
  add_library(backstep_examples_core INTERFACE)
  target_include_directories(backstep_examples_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/../include)
  target_link_libraries(backstep_examples_core INTERFACE Eigen3::Eigen)
  set(BACKSTEP_EXAMPLES_CORE backstep_examples_core)
else()
  set(BACKSTEP_EXAMPLES_CORE backstep::core)
endif()

add_executable(backstep_soak soak.cpp)
target_link_libraries(backstep_soak PRIVATE ${BACKSTEP_EXAMPLES_CORE})
target_compile_options(backstep_soak PRIVATE -Wall -Wextra)

# The firmware source on the host, as the target builds it: no exceptions, no RTTI.
add_executable(backstep_firmware_host firmware/firmware.cpp firmware/host_main.cpp)
target_link_libraries(backstep_firmware_host PRIVATE ${BACKSTEP_EXAMPLES_CORE})
target_include_directories(backstep_firmware_host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/firmware)
target_compile_definitions(backstep_firmware_host PRIVATE EIGEN_NO_IO)
target_compile_options(backstep_firmware_host PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra)
add_test(NAME firmware_host COMMAND backstep_firmware_host)
set_tests_properties(firmware_host PROPERTIES LABELS firmware TIMEOUT 300)
add_test(NAME soak_quick COMMAND backstep_soak 20000)
set_tests_properties(soak_quick PROPERTIES LABELS soak TIMEOUT 300)
