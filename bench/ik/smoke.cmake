# SPDX-License-Identifier: Apache-2.0
# Runs kin-ikbench once for a CTest smoke test (see CMakeLists.txt): -DBIN, -DMODELS, -DROWS (at
# least this many JSON rows), -DFIELD (a field every row must hold), -DALLOWED (a regex: rows of
# a method matching it may hold an "error" instead; NONE for none), -DARGS ('|'-separated).
# Checks semantics only: exit status 0, every stdout line a JSON object with a "bench" field,
# FIELD present unless the row is an allowed error. Prints "SKIPPED: ..." (the test's skip pattern) without the shared models,
# unless -DNEEDS_MODELS=OFF (a run whose built-in chains need none; it reports the shared ones skipped).
if(NOT DEFINED NEEDS_MODELS)
  set(NEEDS_MODELS ON)
endif()
if(NEEDS_MODELS AND NOT EXISTS "${MODELS}/urdf")
  message("SKIPPED: ${MODELS}/urdf not found (the shared robot models)")
  return()
endif()
string(REPLACE "|" ";" ARGS "${ARGS}")
execute_process(COMMAND "${BIN}" ${ARGS} --json
                OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "kin-ikbench ${ARGS} exited with ${rc}\n${err}")
endif()
string(REPLACE ";" "," out "${out}")  # a ';' (in a message) would split a CMake list
string(REPLACE "\n" ";" lines "${out}")
set(count 0)
foreach(line IN LISTS lines)
  if(line STREQUAL "")
    continue()
  endif()
  string(JSON bench ERROR_VARIABLE bad GET "${line}" bench)
  if(bad)
    message(FATAL_ERROR "not a JSON row with a 'bench' field: ${line}\n${bad}")
  endif()
  string(JSON error ERROR_VARIABLE none GET "${line}" error)
  if(NOT none)
    string(JSON method ERROR_VARIABLE no_method GET "${line}" method)
    if(ALLOWED STREQUAL "NONE" OR no_method OR NOT method MATCHES "${ALLOWED}")
      message(FATAL_ERROR "row reports an error: ${line}")
    endif()
  else()
    string(JSON value ERROR_VARIABLE missing GET "${line}" ${FIELD})
    if(missing)
      message(FATAL_ERROR "row without '${FIELD}': ${line}")
    endif()
  endif()
  math(EXPR count "${count} + 1")
endforeach()
if(count LESS ROWS)
  message(FATAL_ERROR "${count} JSON rows, expected at least ${ROWS}\n${out}\n${err}")
endif()
message("kin-ikbench ${ARGS}: ${count} rows, every one with '${FIELD}'")
