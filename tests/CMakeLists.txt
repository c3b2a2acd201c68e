find_package(GTest REQUIRED)
include(GoogleTest)

# All tests/test_*.cpp are one GoogleTest executable, `backstep_tests`; ctest
# still sees every test case on its own (gtest_discover_tests), so
# `ctest -R ClosedLoop` works as before.
#
# Why one executable built in unity groups: every test file instantiates the
# same templates (the plant, the five controllers, the simulation, in double
# and float), and that instantiation, not the test code, is most of the
# build. A group is compiled as one translation unit, so it instantiates them
# once: test_closed_loop + test_determinism + test_faults take 40 s together
# against 112 s apart, the four network tests 118 s against 180, and
# scenario_run with test_motions 85 s against 119 (GCC 12, -O3). Groups are
# chosen by what their files instantiate and sized so the two cores of CI
# stay busy. A test file that is in no group
# builds on its own; put a new file in the group whose headers it uses.
#
# The core's tests are built with EIGEN_RUNTIME_NO_MALLOC and Eigen's checks
# on (support/eigen_checks.hpp, included first into every unit), so a step
# can forbid Eigen's allocator in any build type.
set(BACKSTEP_TEST_GROUPS
  "scenario_run: test_closed_loop test_determinism test_faults test_no_allocation test_adaptive_claims test_traction_limits test_latency_compensation test_noise_robustness test_float_vs_double test_pure_pursuit test_external_command test_motions test_batch test_watchdog_limits"
  "scenario_config: test_cli test_config_loader test_computed_torque test_direct_model test_gain_tuner test_adaptive_wiring test_readme_figures"
  "networks: test_sigmoid_net test_sigmoid_net_realtime test_sigmoid_net_training test_sigmoid_net_text"
  "kernels: test_dynamics test_kinematics test_kanayama test_trajectory test_fixed_waypoints test_rk4 test_wheel_pd test_vector_exp test_float_exp test_sin_cos test_random test_sensors test_actuator test_step_normalisation test_metrics test_closed_loop_sensitivity test_cusps test_wheel_pid test_posture_law"
  "nmpc: test_unicycle_rk4 test_interior_point_qp test_nmpc"
)

file(GLOB BACKSTEP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(backstep_tests ${BACKSTEP_TEST_SOURCES} support/test_paths.cpp)
target_link_libraries(backstep_tests PRIVATE backstep::core backstep::batch backstep_allocation_counter GTest::gtest
                      GTest::gtest_main backstep_warnings)
target_include_directories(backstep_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# -Wno-subobject-linkage: in a unity unit each test file is an included file,
# and GCC then warns about a TEST_F whose fixture is in an anonymous namespace
# (Clang has no such warning).
target_compile_options(backstep_tests PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/support/eigen_checks.hpp
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-subobject-linkage>)
target_compile_definitions(backstep_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# The tests at -O1 in an optimised build: their units are the build's largest (a unity group
# compiled in 86 CPU-s at -O1 against 116 at -O3, GCC 12) and they run a few seconds either way.
# The library, the batch kernels and the CLI they test keep the build type's -O3, and the
# tests' own arithmetic rounds alike at any level (no fast-math; x86-64 has no fused
# multiply-add without -mfma, and the ARM64 build turns contraction off).
if(NOT BACKSTEP_SANITIZE)
  target_compile_options(backstep_tests PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O1>)
endif()
# The paths only in support/test_paths.cpp: the other units stay the same in
# every checkout, so ccache shares them between work trees.
set_source_files_properties(support/test_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "BACKSTEP_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";BACKSTEP_BINARY_DIR=\"${PROJECT_BINARY_DIR}\"")
if(TARGET backstep_config)
  target_link_libraries(backstep_tests PRIVATE backstep::config)
  set(BACKSTEP_TEST_CLI $<TARGET_FILE:backstep_cli>)
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    # A cross build (make test-arm64): the tests run under the emulator, but the shell they
    # start the CLI with is the host's, which cannot exec an aarch64 program: a script runs
    # it under the emulator.
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emulator)
    set(BACKSTEP_TEST_CLI ${CMAKE_CURRENT_BINARY_DIR}/backstep-emulated)
    file(GENERATE OUTPUT ${BACKSTEP_TEST_CLI}
         CONTENT "#!/bin/sh\nexec ${emulator} $<TARGET_FILE:backstep_cli> \"$@\"\n"
         FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
  endif()
  set_property(SOURCE support/test_paths.cpp APPEND PROPERTY COMPILE_DEFINITIONS
    "BACKSTEP_CLI_PATH=\"${BACKSTEP_TEST_CLI}\"")
  add_dependencies(backstep_tests backstep_cli)
endif()

if(BACKSTEP_UNITY_BUILD)
  set_target_properties(backstep_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  foreach(group ${BACKSTEP_TEST_GROUPS})
    string(REGEX MATCH "^[a-z_]+" group_name "${group}")
    string(REGEX REPLACE "^[a-z_]+:" "" names "${group}")
    separate_arguments(names)
    foreach(name ${names})
      set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
      if(EXISTS ${src})
        set_source_files_properties(${src} PROPERTIES UNITY_GROUP ${group_name})
      endif()
    endforeach()
  endforeach()
endif()

gtest_discover_tests(backstep_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# A cross build hands its toolchain and emulator to the outside projects below.
set(BACKSTEP_CONSUMER_CROSS)
if(CMAKE_CROSSCOMPILING_EMULATOR)
  get_filename_component(toolchain "${CMAKE_TOOLCHAIN_FILE}" ABSOLUTE BASE_DIR ${PROJECT_SOURCE_DIR})
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emulator)
  set(BACKSTEP_CONSUMER_CROSS -DTOOLCHAIN=${toolchain} "-DEMULATOR=${emulator}")
endif()

# An outside project against an installed prefix: find_package(backstep) + backstep::core.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
    -DGENERATOR=${CMAKE_GENERATOR}
    -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
    ${BACKSTEP_CONSUMER_CROSS}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 600)

# examples/embed: the smallest robot loop, against the installed package and
# the installed circular scenario (find_package, backstep::core + ::config).
# Not in the sanitizer build: its installed backstep_config is instrumented,
# and an outside project links it without the sanitizer runtime (the ordinary
# build runs this test).
if(TARGET backstep_config AND NOT BACKSTEP_SANITIZE)
  add_test(NAME example_embed
    COMMAND ${CMAKE_COMMAND}
      -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/example_embed
      -DGENERATOR=${CMAKE_GENERATOR}
      -DPROJECT_DIR=${PROJECT_SOURCE_DIR}/examples/embed -DEXECUTABLE=embed
      "-DRUN_ARGS=<prefix>/${CMAKE_INSTALL_DATADIR}/backstep/config/scenarios/circular.yaml"
      -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
      ${BACKSTEP_CONSUMER_CROSS}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(example_embed PROPERTIES LABELS "install;example" TIMEOUT 600)
endif()

# Every public name of the C++ API has a doc comment (Doxygen, warnings as errors).
add_test(NAME doc_comments_cpp
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_comments.sh ${CMAKE_CURRENT_BINARY_DIR}/doc_comments)
set_tests_properties(doc_comments_cpp PROPERTIES LABELS docs TIMEOUT 120)

# Each header's `// Floor N` line: no include points up, and docs/development.md's table is current.
find_program(BACKSTEP_PYTHON3 python3 REQUIRED)
add_test(NAME floors COMMAND ${BACKSTEP_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/floors.py)
set_tests_properties(floors PROPERTIES LABELS docs TIMEOUT 60)
