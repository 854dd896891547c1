find_package(GTest REQUIRED)
include(GoogleTest)

# robustlab_test(NAME SOURCES... LIBS libs...)
function(robustlab_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main robustlab_warnings)
  target_compile_definitions(${name} PRIVATE ROBUSTLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             ROBUSTLAB_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT
    "ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios;ROBUSTLAB_ROBOTS=${CMAKE_SOURCE_DIR}/robots")
endfunction()

robustlab_test(test_models SOURCES test_models.cpp LIBS robustlab_sim)
robustlab_test(test_sim SOURCES test_plant.cpp test_sensing_reference.cpp LIBS robustlab_sim)
robustlab_test(test_metrics SOURCES test_metrics.cpp LIBS robustlab_lab)
robustlab_test(test_params SOURCES test_params.cpp LIBS robustlab_controllers)
# One conformance suite over every registered controller.
robustlab_test(test_conformance SOURCES test_conformance.cpp LIBS robustlab_lab)
# Per-controller tests: tests/controllers/test_<id>.cpp, picked up automatically.
file(GLOB ROBUSTLAB_CONTROLLER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/controllers/*.cpp)
if(ROBUSTLAB_CONTROLLER_TESTS)
  robustlab_test(test_controllers SOURCES ${ROBUSTLAB_CONTROLLER_TESTS} LIBS robustlab_lab)
endif()
# Thesis-claim reproduction tests, one file per preset: tests/reproduction/*.cpp.
file(GLOB ROBUSTLAB_REPRO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/reproduction/*.cpp)
if(ROBUSTLAB_REPRO_TESTS)
  robustlab_test(test_reproduction SOURCES ${ROBUSTLAB_REPRO_TESTS} LIBS robustlab_lab)
endif()
robustlab_test(test_lab SOURCES test_run.cpp test_scenarios.cpp test_numbers.cpp LIBS robustlab_lab)
# The CLI end to end (exit codes, CSV, determinism).
add_test(NAME labctl_cli COMMAND ${CMAKE_COMMAND} -DLABCTL=$<TARGET_FILE:labctl> -DWORK=${CMAKE_BINARY_DIR}/cli-test
         -P ${CMAKE_CURRENT_SOURCE_DIR}/labctl_cli.cmake)
set_tests_properties(labctl_cli PROPERTIES ENVIRONMENT "ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios")
robustlab_test(test_alloc SOURCES test_alloc.cpp LIBS robustlab_lab)
add_subdirectory(hardware)
add_subdirectory(db)
add_subdirectory(cool)
robustlab_test(test_servo_plant SOURCES test_servo_plant.cpp LIBS robustlab_lab)

# The dashboard: unit tests (vitest) and, once labd is built, the end-to-end
# test in Debian's headless Chromium against a real labd.
find_program(ROBUSTLAB_NPM npm)
if(ROBUSTLAB_NPM AND EXISTS ${CMAKE_SOURCE_DIR}/web/package.json)
  add_test(NAME web_unit COMMAND ${ROBUSTLAB_NPM} test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/web)
  if(TARGET labd)
    add_test(NAME web_e2e COMMAND ${ROBUSTLAB_NPM} run e2e WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/web)
    set_tests_properties(web_e2e PROPERTIES RUN_SERIAL TRUE TIMEOUT 900 ENVIRONMENT
      "LABD_BIN=$<TARGET_FILE:labd>;E2E_SCREENSHOT=${CMAKE_BINARY_DIR}/dashboard.png;ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios;ROBUSTLAB_ROBOTS=${CMAKE_SOURCE_DIR}/robots")
  endif()
endif()
add_subdirectory(server)
add_subdirectory(studies)
add_subdirectory(exercises)

# docs/reproduction's generated tables against what `labctl compare --markdown` prints now
# (issue 17 #7). All presets: about 30 s on the 2-core machine.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME reproduction_docs
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/reproduction_docs.py --check
                   --labctl $<TARGET_FILE:labctl> --docs ${CMAKE_SOURCE_DIR}/docs/reproduction)
  set_tests_properties(reproduction_docs PROPERTIES TIMEOUT 600 ENVIRONMENT
    "ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios;ROBUSTLAB_ROBOTS=${CMAKE_SOURCE_DIR}/robots")
endif()
