add_library(robustlab_lab
  src/recorder.cpp
  src/metrics.cpp
  src/scenario.cpp
  src/plants.cpp
  src/contact_plants.cpp
  src/experiment.cpp
  src/run.cpp
  src/output.cpp
  src/metric_defs.cpp
  src/numbers.cpp
)
add_library(robustlab::lab ALIAS robustlab_lab)
target_include_directories(robustlab_lab PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_lab PUBLIC robustlab_controllers robustlab_sim nlohmann_json::nlohmann_json
                      PRIVATE robustlab_warnings)
target_compile_definitions(robustlab_lab PRIVATE ROBUSTLAB_SCENARIO_DIR="${ROBUSTLAB_SCENARIO_DIR}")
