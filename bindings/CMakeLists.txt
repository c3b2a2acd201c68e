# The Python extension backstep._core (pybind11). Built by pyproject.toml
# (scikit-build-core) with -DBACKSTEP_BUILD_PYTHON=ON -DBACKSTEP_BUILD_TESTS=OFF;
# the Python sources in python/backstep/ are packaged by scikit-build-core.
if(NOT TARGET backstep::config)
  message(FATAL_ERROR "BACKSTEP_BUILD_PYTHON needs the configuration library (backstep::config): "
                      "configure with BACKSTEP_BUILD_CLI=ON (yaml-cpp, nlohmann-json, CLI11)")
endif()

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

file(GLOB BACKSTEP_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no LTO (its link alone took most of the build) and no strip.
pybind11_add_module(_core MODULE NO_EXTRAS ${BACKSTEP_PYTHON_SOURCES})
target_link_libraries(_core PRIVATE backstep::core backstep::config backstep::batch backstep_warnings)
target_compile_definitions(_core PRIVATE BACKSTEP_VERSION="${PROJECT_VERSION}")
# Two units of four files at most: pybind11 and the core's templates are
# instantiated twice instead of seven times (the two cores of a build each take one).
if(BACKSTEP_UNITY_BUILD)
  set_target_properties(_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
endif()

# Into the wheel's backstep/ package (scikit-build-core installs the
# `python` component only); elsewhere into a site-packages-like folder.
if(SKBUILD)
  set(BACKSTEP_PYTHON_DEST backstep)
else()
  set(BACKSTEP_PYTHON_DEST ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages/backstep)
  install(DIRECTORY python/backstep/ DESTINATION ${BACKSTEP_PYTHON_DEST} COMPONENT python
          PATTERN "__pycache__" EXCLUDE)
endif()
install(TARGETS _core LIBRARY DESTINATION ${BACKSTEP_PYTHON_DEST} COMPONENT python)
