# Plain user-facing words at the source: the catalogue text that the CLI, the API, the
# dashboard and the HTML reports show (`labctl controllers --json`, `labctl scenarios --json`)
# carries no internal notes — no references to the project's specification ("SPEC 3"), to
# source files ("see the header"), to the repository's docs folder, to preset keys
# ("reference.space") or developer markers. Equation numbers of the thesis stay.
set(PATTERNS
    "SPEC"
    "[Ss]ee the header"
    "[Hh]eader"
    "docs/"
    "TODO"
    "FIXME"
    "XXX"
    "[Ii]ssue [0-9]"
    "(reference|nominal|plant|sensing|metrics)\\.[a-z_]+")

foreach(what controllers scenarios)
  execute_process(COMMAND ${LABCTL} ${what} --json RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "labctl ${what} --json exited ${rc}: ${err}")
  endif()
  string(LENGTH "${out}" n)
  if(n LESS 1000)
    message(FATAL_ERROR "labctl ${what} --json printed only ${n} characters")
  endif()
  # semicolons would split CMake lists
  string(REPLACE ";" "," out "${out}")
  set(found "")
  foreach(p IN LISTS PATTERNS)
    # the JSON string the pattern sits in, to name it in the message
    string(REGEX MATCHALL "\"[^\"]*${p}[^\"]*\"" hits "${out}")
    foreach(h IN LISTS hits)
      string(APPEND found "\n  ${p}: ${h}")
    endforeach()
  endforeach()
  if(found)
    message(FATAL_ERROR "labctl ${what} --json shows internal wording:${found}")
  endif()
endforeach()

# The check itself: a text with an internal note is caught.
string(REGEX MATCH "\"[^\"]*SPEC[^\"]*\"" probe "{\"equation\": \"(2.17) corrected per SPEC 3\"}")
if(NOT probe)
  message(FATAL_ERROR "the wording check does not catch \"SPEC 3\"")
endif()
