# The smallest robot loop, built against an installed backstep:
#   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.20)
project(backstep_embed LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(backstep CONFIG REQUIRED)
add_executable(embed main.cpp)
# core: the header-only controllers; config: the scenario loader (yaml-cpp).
target_link_libraries(embed PRIVATE backstep::core backstep::config)
