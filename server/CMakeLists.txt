find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(Threads REQUIRED)
find_package(CLI11 CONFIG QUIET)

# The API is a route table (src/routes.cpp) over handlers grouped by area
# (src/handlers_<area>.cpp); api.cpp routes and guards, http_server.cpp is the transport.
add_library(robustlab_server
  src/frames.cpp
  src/run_manager.cpp
  src/permissions.cpp
  src/routes.cpp
  src/handler_util.cpp
  src/handlers_catalogue.cpp
  src/handlers_runs.cpp
  src/handlers_series.cpp
  src/handlers_reports.cpp
  src/handlers_history.cpp
  src/handlers_hardware.cpp
  src/handlers_static.cpp
  src/handlers_exercises.cpp
  src/request_policy.cpp
  src/api.cpp
  src/report.cpp
  src/worker_pool.cpp
  src/http_session.cpp
  src/ws_session.cpp
  src/http_server.cpp
)
add_library(robustlab::server ALIAS robustlab_server)
target_include_directories(robustlab_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_server PUBLIC robustlab_exercises robustlab_hardware robustlab_db robustlab_lab robustlab_controllers robustlab_sim
                      Boost::system Threads::Threads PRIVATE robustlab_warnings)

add_executable(labd labd.cpp)
target_link_libraries(labd PRIVATE robustlab_server robustlab_warnings)
if(CLI11_FOUND)
  target_link_libraries(labd PRIVATE CLI11::CLI11)
endif()
# Default dashboard: the source tree's web/dist (checked at start-up).
target_compile_definitions(labd PRIVATE ROBUSTLAB_WEB_DIST="${CMAKE_SOURCE_DIR}/web/dist")
