# cmake -P check: which project headers a target's own sources can include. Run by the
# IncludeVisibility.* tests (tests/layers/CMakeLists.txt) with
#   COMPILER  the C++ compiler
#   INCLUDES  the target's include directories (its own and its links' PUBLIC ones), '|'-joined
#   SEES      headers that must be found, '|'-joined (proves the probe itself works)
#   HIDES     headers of libraries the target does not link: each must fail as "not found"
#   WORK      a scratch folder
# Only the preprocessor runs: a missing include is a preprocessor error.
cmake_minimum_required(VERSION 3.25)
foreach(var COMPILER INCLUDES WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_include_visibility: ${var} is not set")
  endif()
endforeach()
string(REPLACE "|" ";" includes "${INCLUDES}")
string(REPLACE "|" ";" sees "${SEES}")
string(REPLACE "|" ";" hides "${HIDES}")
set(flags -std=c++20 -E -x c++ -o /dev/null)
foreach(dir IN LISTS includes)
  list(APPEND flags -I${dir})
endforeach()
file(MAKE_DIRECTORY ${WORK})

set(failures "")
set(n 0)
foreach(header IN LISTS sees hides)
  math(EXPR n "${n} + 1")
  set(probe ${WORK}/probe_${n}.cpp)
  file(WRITE ${probe} "#include \"${header}\"\n")
  execute_process(COMMAND ${COMPILER} ${flags} ${probe}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(header IN_LIST sees)
    if(NOT rc EQUAL 0)
      string(APPEND failures "  ${header}: must be visible, but:\n${out}\n")
    endif()
  else()
    # Hidden: the probe's own include is not found. Any other outcome (it preprocessed, or it
    # was found and something inside it failed) means the header is visible.
    string(REPLACE "." "\\." pattern "${header}")
    if(rc EQUAL 0 OR NOT out MATCHES "probe_${n}\\.cpp:1:[0-9:]* fatal error: ${pattern}: No such file|'${pattern}' file not found")
      string(APPEND failures "  ${header}: must NOT be visible (its library is not linked), "
                             "but it was found\n")
    endif()
  endif()
endforeach()
if(failures)
  message(FATAL_ERROR "include visibility:\n${failures}")
endif()
list(LENGTH sees n_sees)
list(LENGTH hides n_hides)
message(STATUS "include visibility: ${n_sees} header(s) visible, ${n_hides} hidden, as required")
