# The edges: YAML configuration, CSV/JSON output (backstep::config) and the CLI.
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

file(GLOB BACKSTEP_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/backstep_io/*.cpp)
add_library(backstep_config STATIC ${BACKSTEP_IO_SOURCES})
add_library(backstep::config ALIAS backstep_config)
set_target_properties(backstep_config PROPERTIES EXPORT_NAME config POSITION_INDEPENDENT_CODE ON)
target_include_directories(backstep_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(backstep_config PUBLIC backstep::core PRIVATE yaml-cpp $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
                      $<BUILD_INTERFACE:backstep_warnings>)

file(GLOB BACKSTEP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(backstep_cli ${BACKSTEP_CLI_SOURCES})
set_target_properties(backstep_cli PROPERTIES OUTPUT_NAME backstep)
target_link_libraries(backstep_cli PRIVATE backstep::config CLI11::CLI11 backstep_warnings)

install(TARGETS backstep_config EXPORT backstepTargets)
install(TARGETS backstep_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY backstep_io DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/backstep/config)
