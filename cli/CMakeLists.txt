find_package(CLI11 CONFIG QUIET)
# One file per command group (cli/command.hpp); labctl.cpp registers them.
add_executable(labctl
  labctl.cpp
  cmd_catalogue.cpp
  cmd_run.cpp
  cmd_hardware.cpp
  cmd_study.cpp
  cmd_tune.cpp
  cmd_exercises.cpp
)
target_include_directories(labctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(labctl PRIVATE robustlab_exercises robustlab_studies robustlab_lab robustlab_hardware robustlab_warnings)
if(CLI11_FOUND)
  target_link_libraries(labctl PRIVATE CLI11::CLI11)
endif()
