find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CLI11 CONFIG QUIET)
# MATLAB files (GET /api/runs/{id}/export.mat): Debian's libmatio-dev.
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

# labd's version and git revision (server/build_info.cmake, at every build;
# -DROBUSTLAB_GIT_REVISION=... for a tree without .git).
set(ROBUSTLAB_GIT_REVISION "" CACHE STRING "git revision to report when the source tree has no .git")
set(ROBUSTLAB_BUILD_INFO ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.cpp)
add_custom_target(robustlab_build_info
  COMMAND ${CMAKE_COMMAND} -DOUT=${ROBUSTLAB_BUILD_INFO} -DVERSION=${PROJECT_VERSION} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DREVISION=${ROBUSTLAB_GIT_REVISION} -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${ROBUSTLAB_BUILD_INFO}
  COMMENT "labd version and git revision" VERBATIM)

# The API is a route table (src/routes.cpp) over handlers grouped by area
# (src/handlers_<area>.cpp); api.cpp routes and guards, http_server.cpp is the transport.
add_library(robustlab_server
  src/frames.cpp
  src/run_manager.cpp
  src/run_writer.cpp
  src/live_run.cpp
  src/run_stream.cpp
  src/permissions.cpp
  src/access.cpp
  src/arm_schedule.cpp
  src/routes.cpp
  src/handler_util.cpp
  src/handlers_catalogue.cpp
  src/handlers_runs.cpp
  src/handlers_series.cpp
  src/handlers_reports.cpp
  src/handlers_history.cpp
  src/handlers_hardware.cpp
  src/handlers_static.cpp
  src/handlers_accounts.cpp
  src/handlers_audit.cpp
  src/handlers_bookings.cpp
  src/handlers_camera.cpp
  src/camera.cpp
  src/handlers_exercises.cpp
  src/request_policy.cpp
  src/handlers_studies.cpp
  src/study_manager.cpp
  src/api.cpp
  src/tls.cpp
  src/worker_pool.cpp
  src/http_session.cpp
  src/ws_session.cpp
  src/http_server.cpp
  # Reports (HTML, PDF, MATLAB): one template used by the API and labctl.
  src/report/text.cpp
  src/report/ticks.cpp
  src/report/svg_plot.cpp
  src/report/model.cpp
  src/report/style.cpp
  src/report/sections_run.cpp
  src/report/sections_setup.cpp
  src/report/sections_results.cpp
  src/report/plots.cpp
  src/report/run_report.cpp
  src/report/compare_report.cpp
  src/report/pdf.cpp
  src/report/mat_export.cpp
  ${ROBUSTLAB_BUILD_INFO}
)
add_library(robustlab::server ALIAS robustlab_server)
add_dependencies(robustlab_server robustlab_build_info)
target_include_directories(robustlab_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_server PUBLIC robustlab_exercises robustlab_studies robustlab_hardware robustlab_db robustlab_lab robustlab_controllers robustlab_sim
                      Boost::system OpenSSL::SSL OpenSSL::Crypto Threads::Threads PRIVATE PkgConfig::MATIO robustlab_warnings)

add_executable(labd labd.cpp)
target_link_libraries(labd PRIVATE robustlab_server robustlab_warnings)
if(CLI11_FOUND)
  target_link_libraries(labd PRIVATE CLI11::CLI11)
endif()
# Default dashboard: the source tree's web/dist (checked at start-up).
target_compile_definitions(labd PRIVATE ROBUSTLAB_WEB_DIST="${CMAKE_SOURCE_DIR}/web/dist")
