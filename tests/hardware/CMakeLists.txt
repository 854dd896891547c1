# Hardware-layer tests: protocol vectors, control table and units, bus over a
# pseudo-terminal, servo model, emulator sessions, fault injection, safety.
if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

add_executable(test_hardware
  protocol_test.cpp
  control_table_test.cpp
  servo_model_test.cpp
  emulator_test.cpp
  arm_test.cpp
  pty_session_test.cpp
  calibration_test.cpp
  backend_test.cpp
  truth_test.cpp
  supervision_test.cpp
  adapter_test.cpp
  driver_test.cpp
  canopen_test.cpp
)
target_link_libraries(test_hardware PRIVATE robustlab_hardware GTest::gtest_main robustlab_warnings)
# Some tests run `labctl hw …` as a separate program (port locking, exit codes, the driver process).
if(TARGET labctl)
  target_compile_definitions(test_hardware PRIVATE LABCTL_PATH="$<TARGET_FILE:labctl>")
  add_dependencies(test_hardware labctl)
endif()
# The Chapter 5 presets through the driver need the lab's run loop.
if(TARGET robustlab_lab)
  target_sources(test_hardware PRIVATE ch5_driver_test.cpp)
  target_link_libraries(test_hardware PRIVATE robustlab_lab)
endif()
gtest_discover_tests(test_hardware DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
