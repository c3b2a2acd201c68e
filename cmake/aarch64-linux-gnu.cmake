# Cross-compiling for ARM64 Linux (make test-arm64, mk/arm64.mk): Debian's
# g++-aarch64-linux-gnu, the arm64 libraries from Debian multiarch
# (GoogleTest in /usr/lib/aarch64-linux-gnu, yaml-cpp unpacked), the header-only ones
# (Eigen, CLI11, nlohmann-json) from the host, and every aarch64 program
# the build or ctest runs (GoogleTest's test discovery, the tests, the
# CLI) under QEMU's user-mode emulator.
#
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# yaml-cpp's arm64 development files, unpacked from Debian's package by
# mk/arm64.mk (installing libyaml-cpp-dev:arm64 would remove the host's):
# its CMake package is relocatable, and the programs find its shared
# library through their build RPATH, which QEMU resolves on the host.
set(BACKSTEP_ARM64_YAML_ROOT ${CMAKE_CURRENT_LIST_DIR}/../.arm64-sysroot CACHE PATH "Where mk/arm64.mk unpacked libyaml-cpp-dev:arm64")
# (FORCE over a cached path that is gone: a tree configured when the package was installed.)
if(EXISTS ${BACKSTEP_ARM64_YAML_ROOT}/usr/lib/aarch64-linux-gnu/cmake/yaml-cpp AND NOT EXISTS "${yaml-cpp_DIR}")
  set(yaml-cpp_DIR ${BACKSTEP_ARM64_YAML_ROOT}/usr/lib/aarch64-linux-gnu/cmake/yaml-cpp CACHE PATH "" FORCE)
endif()

# The arm64 C library and loader of the cross toolchain (libc6-arm64-cross).
set(BACKSTEP_AARCH64_SYSROOT /usr/aarch64-linux-gnu CACHE PATH "The aarch64 libraries QEMU loads programs with")
find_program(BACKSTEP_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR ${BACKSTEP_QEMU_AARCH64} -L ${BACKSTEP_AARCH64_SYSROOT})
