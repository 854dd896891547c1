# Exercises: the grading engine (each criterion kind, boundaries, missing
# metrics, diverged runs), the format's errors, and the shipped course — every
# task's reference solution passes and its typical wrong answer fails
# (`labctl exercises check ID`, one test per exercise).
robustlab_test(test_exercises SOURCES test_grading.cpp test_exercise_format.cpp test_submission_store.cpp LIBS robustlab_exercises)
file(GLOB ROBUSTLAB_EXERCISE_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/exercises/*/exercise.json)
foreach(f ${ROBUSTLAB_EXERCISE_FILES})
  get_filename_component(dir ${f} DIRECTORY)
  get_filename_component(id ${dir} NAME)
  add_test(NAME exercise_check_${id} COMMAND $<TARGET_FILE:labctl> exercises check ${id})
  set_tests_properties(exercise_check_${id} PROPERTIES TIMEOUT 600 ENVIRONMENT
    "ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios;ROBUSTLAB_ROBOTS=${CMAKE_SOURCE_DIR}/robots;ROBUSTLAB_EXERCISES=${CMAKE_SOURCE_DIR}/exercises")
endforeach()
