# Reports: their parts, every preset's report (HTML, and PDF where Chromium is
# installed), the MATLAB round trip (matio and, where installed, Octave).
pkg_check_modules(MATIO_TEST REQUIRED IMPORTED_TARGET matio)
robustlab_test(test_reports SOURCES test_report_parts.cpp test_report_presets.cpp test_mat_export.cpp
               test_report_task_space.cpp
               LIBS robustlab_server PkgConfig::MATIO_TEST)
target_include_directories(test_reports PRIVATE ${CMAKE_SOURCE_DIR}/server/src/report)
