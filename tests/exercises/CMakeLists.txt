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
# The exercises through labd over real sockets (attempts, submissions, override, CSV, preview).
robustlab_test(test_exercises_api SOURCES test_exercises_api.cpp LIBS robustlab_server)
target_compile_definitions(test_exercises_api PRIVATE LABD_PATH="$<TARGET_FILE:labd>")
add_dependencies(test_exercises_api labd)
# The same with accounts: students submit their own runs, instructors grade their class.
robustlab_test(test_exercises_accounts SOURCES test_exercises_accounts.cpp LIBS robustlab_server)
target_compile_definitions(test_exercises_accounts PRIVATE LABD_PATH="$<TARGET_FILE:labd>")
add_dependencies(test_exercises_accounts labd)
# Issue 12's flow in Debian's headless Chromium against a real labd: exercise 3 opened,
# run, submitted and graded on the page; the grade table and its CSV (web/e2e/run-exercises-e2e.mjs).
if(ROBUSTLAB_NPM AND EXISTS ${CMAKE_SOURCE_DIR}/web/package.json AND TARGET labd)
  add_test(NAME web_e2e_exercises COMMAND ${ROBUSTLAB_NPM} run e2e:exercises WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/web)
  set_tests_properties(web_e2e_exercises PROPERTIES RUN_SERIAL TRUE TIMEOUT 900 ENVIRONMENT
    "LABD_BIN=$<TARGET_FILE:labd>;ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios;ROBUSTLAB_ROBOTS=${CMAKE_SOURCE_DIR}/robots;ROBUSTLAB_EXERCISES=${CMAKE_SOURCE_DIR}/exercises")
endif()
