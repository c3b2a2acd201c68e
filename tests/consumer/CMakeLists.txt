# A project outside backstep that uses only its installed package.
cmake_minimum_required(VERSION 3.20)
project(backstep_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(backstep CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE backstep::core)
