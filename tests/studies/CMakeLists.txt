# The study engine: the format and its errors, sampling, determinism whatever
# --jobs or sharding, resumption, storage and export; labctl study/tune end to
# end; and a real single-node Slurm (skipped with the reason where it cannot start).
robustlab_test(test_studies SOURCES test_study_format.cpp test_design.cpp test_runner.cpp test_tune.cpp test_slurm_job.cpp LIBS robustlab_studies)
add_test(NAME labctl_study COMMAND ${CMAKE_COMMAND} -DLABCTL=$<TARGET_FILE:labctl> -DWORK=${CMAKE_BINARY_DIR}/study-cli-test
         -DSOURCE=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/labctl_study.cmake)
set_tests_properties(labctl_study PROPERTIES ENVIRONMENT "ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios")
# A real single-node Slurm (skipped, with the reason, where it cannot start).
add_test(NAME slurm_study COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:labctl> ${CMAKE_SOURCE_DIR}/scenarios)
set_tests_properties(slurm_study PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
# The study page in Debian's headless Chromium against a real labd (a tiny study: 8 runs of 1 s).
find_program(ROBUSTLAB_NPM npm)
if(ROBUSTLAB_NPM AND EXISTS ${CMAKE_SOURCE_DIR}/web/package.json AND TARGET labd)
  add_test(NAME web_e2e_studies COMMAND ${ROBUSTLAB_NPM} run e2e:studies WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/web)
  set_tests_properties(web_e2e_studies PROPERTIES RUN_SERIAL TRUE TIMEOUT 600 ENVIRONMENT
    "LABD_BIN=$<TARGET_FILE:labd>;ROBUSTLAB_SCENARIOS=${CMAKE_SOURCE_DIR}/scenarios;ROBUSTLAB_ROBOTS=${CMAKE_SOURCE_DIR}/robots")
endif()
