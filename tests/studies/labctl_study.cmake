# labctl study run|export|list and labctl tune end to end: exit codes, the
# final "N runs in T s (R runs/s)" line, resumption, exports, bad input.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})

function(expect_exit code)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL ${code})
    message(FATAL_ERROR "'${ARGN}' exited ${rc}, expected ${code}\nstdout: ${out}\nstderr: ${err}")
  endif()
  set(LAST_OUT "${out}" PARENT_SCOPE)
  set(LAST_ERR "${err}" PARENT_SCOPE)
endfunction()

function(expect_match text regex what)
  if(NOT text MATCHES "${regex}")
    message(FATAL_ERROR "${what}: '${regex}' not in:\n${text}")
  endif()
endfunction()

file(WRITE ${WORK}/grid.json [=[
{"id": "cli-grid", "scenario": "ch2-regulation", "controller": "smc", "duration": 0.5,
 "design": {"gains": {"k": {"min": 2, "max": 20, "steps": 3}, "W": [50, 200]}},
 "objectives": [{"metric": "rmse", "joint": "mean"}], "series": {"best": 1}}
]=])
set(DB ${WORK}/s.db)

expect_exit(0 ${LABCTL} study run ${WORK}/grid.json --db ${DB} --jobs 2)
expect_match("${LAST_OUT}" "\n6 runs in [0-9.]+ s \\([0-9.]+ runs/s\\)\n$" "final line")
expect_match("${LAST_OUT}" "6/6 runs stored" "summary")
expect_match("${LAST_OUT}" "1 series stored" "best series")
expect_match("${LAST_ERR}" "6/6 \\(100%\\)" "progress on stderr")
# Resumed: nothing left to run.
expect_exit(0 ${LABCTL} study run ${WORK}/grid.json --db ${DB} --no-progress)
expect_match("${LAST_OUT}" "\n0 runs in " "rerun")
expect_match("${LAST_OUT}" "6 already there" "rerun summary")

expect_exit(0 ${LABCTL} study export ${WORK}/grid.json --db ${DB} --out ${WORK}/s.csv)
file(STRINGS ${WORK}/s.csv lines)
list(LENGTH lines n)
if(NOT n EQUAL 7)
  message(FATAL_ERROR "export: ${n} lines, expected a header and 6 rows")
endif()
list(GET lines 0 header)
expect_match("${header}" "^index,point,plant,seed,W,k,status,t_end,conditions_hold,feasible,objective,rmse.mean," "CSV header")
expect_exit(0 ${LABCTL} study export cli-grid --db ${DB} --format json)
string(JSON total GET "${LAST_OUT}" total)
string(JSON nruns LENGTH "${LAST_OUT}" runs)
if(NOT total EQUAL 6 OR NOT nruns EQUAL 6)
  message(FATAL_ERROR "export json: total ${total}, runs ${nruns}")
endif()
expect_exit(0 ${LABCTL} study list --db ${DB})
expect_match("${LAST_OUT}" "cli-grid  design  ch2-regulation/smc  6/6  complete" "list")

# Bad input: exit 2, naming what is allowed.
file(WRITE ${WORK}/bad.json [=[{"id": "bad", "scenario": "ch2-regulation", "controller": "smc",
 "design": {"gains": {"kk": [1, 2]}}}]=])
expect_exit(2 ${LABCTL} study run ${WORK}/bad.json --db ${DB})
expect_match("${LAST_ERR}" "'kk' is not a parameter of smc; allowed: lambda" "unknown gain")
expect_exit(2 ${LABCTL} study run ${WORK}/grid.json --db ${DB} --shard 3/2)
expect_match("${LAST_ERR}" "0 ≤ i < N" "bad shard")
expect_exit(2 ${LABCTL} study export nope --db ${DB})
expect_match("${LAST_ERR}" "stored: cli-grid" "unknown study")
# A changed study is not mixed with the stored one.
file(READ ${WORK}/grid.json text)
string(REPLACE "0.5" "0.4" text "${text}")
file(WRITE ${WORK}/grid2.json "${text}")
expect_exit(1 ${LABCTL} study run ${WORK}/grid2.json --db ${DB})
expect_match("${LAST_ERR}" "--replace" "changed study")
expect_exit(0 ${LABCTL} study run ${WORK}/grid2.json --db ${DB} --replace --no-progress)
expect_match("${LAST_OUT}" "\n6 runs in " "replaced")

# Tuning: a small budget still beats the preset's gains with the conditions holding.
file(READ ${SOURCE}/studies/ch2-ibsmc-tune.json text)
string(JSON text SET "${text}" tune global evaluations 20)
string(JSON text SET "${text}" tune local evaluations 20)
string(JSON text SET "${text}" duration 2)
file(WRITE ${WORK}/tune.json "${text}")
expect_exit(0 ${LABCTL} tune ${WORK}/tune.json --db ${DB} --jobs 1)
expect_match("${LAST_OUT}" "conditions: all hold" "tune conditions")
expect_match("${LAST_OUT}" "objective settling_time.max \\+ 1e-05·tv.sum: preset [0-9.]+ -> tuned [0-9.]+ \\(-[0-9.]+ %\\)" "tune objective")
expect_exit(2 ${LABCTL} tune ${WORK}/grid.json --db ${DB})
expect_match("${LAST_ERR}" "has no 'tune' section" "no tune section")
