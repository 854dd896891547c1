# robustlab_hardware: Dynamixel Protocol 1.0 driver, servo-bus emulator, the
# arm backend (rl::sim::Plant over the bus), safety supervisor, calibration.
# Depends on robustlab_sim (Plant, servo model); nothing depends on it but the
# CLI, the server and its tests.
find_package(Threads REQUIRED)

add_library(robustlab_hardware
  src/protocol.cpp
  src/control_table.cpp
  src/serial_baud.cpp
  src/transport.cpp
  src/port_lock.cpp
  src/bus.cpp
  src/torque.cpp
  src/realtime.cpp
  src/emulator.cpp
  src/pty_emulator.cpp
  src/arm_config.cpp
  src/arm_status.cpp
  src/safety.cpp
  src/arm.cpp
  src/arm_cycle.cpp
  src/arm_approach.cpp
  src/calibration.cpp
  src/commands.cpp
  src/setup_commands.cpp
  src/driver_process.cpp
  src/driver_client.cpp
  src/local_backend.cpp
  src/can.cpp
  src/canopen.cpp
)
target_include_directories(robustlab_hardware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_hardware
  PUBLIC robustlab_sim nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE robustlab_lab robustlab_warnings)  # lab: the shared number parser (lab/numbers.hpp)
target_compile_definitions(robustlab_hardware PUBLIC
  ROBUSTLAB_HARDWARE_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")

# The hardware benchmark lives in bench/ but is defined here so that it builds
# with the library (Google Benchmark from Debian's libbenchmark-dev).
if(ROBUSTLAB_BUILD_BENCH AND EXISTS ${CMAKE_SOURCE_DIR}/bench/bench_hardware.cpp)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(bench_hardware ${CMAKE_SOURCE_DIR}/bench/bench_hardware.cpp)
    target_link_libraries(bench_hardware PRIVATE robustlab_hardware benchmark::benchmark robustlab_warnings)
  endif()
endif()
