# labd tests: the server as a subprocess on a free port, over real sockets.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(MATIO_SERVER_TEST REQUIRED IMPORTED_TARGET matio)
robustlab_test(test_server SOURCES test_labd.cpp test_labd_hardware.cpp test_labd_hardware_tracking.cpp test_labd_history.cpp test_labd_studies.cpp
               test_routes.cpp test_labd_reports.cpp test_permissions.cpp test_accounts_api.cpp test_camera.cpp test_tls.cpp
               LIBS robustlab_db robustlab_server PkgConfig::MATIO_SERVER_TEST)
target_compile_definitions(test_server PRIVATE LABD_PATH="$<TARGET_FILE:labd>" LABCTL_PATH="$<TARGET_FILE:labctl>")
add_dependencies(test_server labd labctl)
# Issue 18: what hostile clients, damaged or full disks, second instances and crashes must not do.
robustlab_test(test_server_hardening SOURCES test_labd_hardening.cpp test_labd_resources.cpp test_labd_storage.cpp LIBS robustlab_db robustlab_server PkgConfig::SQLITE3)
target_compile_definitions(test_server_hardening PRIVATE LABD_PATH="$<TARGET_FILE:labd>" LABCTL_PATH="$<TARGET_FILE:labctl>")
add_dependencies(test_server_hardening labd labctl)
# Item 3 in a real browser: a page of another origin cannot drive labd (headless Chromium,
# playwright-core from web/node_modules).
find_program(ROBUSTLAB_NODE node)
if(ROBUSTLAB_NODE AND EXISTS ${CMAKE_SOURCE_DIR}/web/package.json)
  add_test(NAME labd_cross_site COMMAND ${ROBUSTLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/cross_site.mjs)
  set_tests_properties(labd_cross_site PROPERTIES RUN_SERIAL TRUE TIMEOUT 300 ENVIRONMENT
    "LABD_BIN=$<TARGET_FILE:labd>;ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios")
endif()
# A short smoke run of the hostile-request fuzzer (the full 10^5-request run: scripts/fuzz_labd.py).
find_program(ROBUSTLAB_PYTHON python3)
if(ROBUSTLAB_PYTHON)
  add_test(NAME labd_fuzz_smoke COMMAND ${ROBUSTLAB_PYTHON} ${CMAKE_SOURCE_DIR}/scripts/fuzz_labd.py
           --labd $<TARGET_FILE:labd> --requests 3000 --seconds 120 --threads 4)
  set_tests_properties(labd_fuzz_smoke PROPERTIES TIMEOUT 300 ENVIRONMENT "ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios")
endif()
