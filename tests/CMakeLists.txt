find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is one GoogleTest executable. The core's tests are
# built with EIGEN_RUNTIME_NO_MALLOC so a step can forbid Eigen's allocator.
file(GLOB BACKSTEP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${BACKSTEP_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE backstep::core backstep_allocation_counter GTest::gtest GTest::gtest_main
    backstep_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE EIGEN_RUNTIME_NO_MALLOC
    BACKSTEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BACKSTEP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(TARGET backstep_config)
    target_link_libraries(${name} PRIVATE backstep::config)
    target_compile_definitions(${name} PRIVATE BACKSTEP_CLI_PATH="$<TARGET_FILE:backstep_cli>")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endforeach()

# An outside project against an installed prefix: find_package(backstep) + backstep::core.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 600)
