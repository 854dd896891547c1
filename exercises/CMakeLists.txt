# Teaching-lab exercises: the format (docs/exercises.md), the grading engine and
# running a task's solutions. The exercises themselves are the folders beside
# this file (exercises/<id>/exercise.json).
add_library(robustlab_exercises
  src/json_read.cpp
  src/exercise.cpp
  src/parse_task.cpp
  src/exercise_json.cpp
  src/outcome.cpp
  src/grading.cpp
  src/solve.cpp
)
add_library(robustlab::exercises ALIAS robustlab_exercises)
target_include_directories(robustlab_exercises PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_exercises PUBLIC robustlab_studies robustlab_db robustlab_lab nlohmann_json::nlohmann_json
                      PRIVATE robustlab_warnings)
target_compile_definitions(robustlab_exercises PRIVATE ROBUSTLAB_EXERCISE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
