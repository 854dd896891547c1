cmake_minimum_required(VERSION 3.22)
project(RobustLab VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(ROBUSTLAB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ROBUSTLAB_BUILD_BENCH "Build the Google Benchmark programs" ON)

# Warnings for the project's own targets only (third-party headers are SYSTEM).
add_library(robustlab_warnings INTERFACE)
target_compile_options(robustlab_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)

# Where the shipped presets and robot descriptions live; binaries may override it
# with --scenarios or ROBUSTLAB_SCENARIOS.
set(ROBUSTLAB_SCENARIO_DIR "${CMAKE_SOURCE_DIR}/scenarios")
set(ROBUSTLAB_DATA_DIR "${CMAKE_SOURCE_DIR}")

# Dependency order (one way): sim <- controllers <- lab <- {hardware, db} <- studies <- exercises <- server.
add_subdirectory(sim)
add_subdirectory(controllers)
add_subdirectory(lab)
add_subdirectory(hardware)
add_subdirectory(db)
add_subdirectory(studies)
add_subdirectory(exercises)
add_subdirectory(server)
add_subdirectory(cli)

if(ROBUSTLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ROBUSTLAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
