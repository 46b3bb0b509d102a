# Runs the layer check (cmake/CheckLayers.cmake) on a fixture tree and checks what it says:
#   cmake -DCHECK=<CheckLayers.cmake> -DROOT=<fixture> -DVIOLATIONS=<n> [-DEXPECT=<line>|<line>…] -P expect.cmake
# VIOLATIONS is how many the fixture has (0: the check must pass); every EXPECT line must be
# among the check's output.
execute_process(COMMAND ${CMAKE_COMMAND} -DROOT=${ROOT} -P ${CHECK}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(text "${out}${err}")
message("${text}")
string(REGEX MATCHALL "layer violation: [^\n]*" lines "${text}")
list(LENGTH lines n)
if(NOT n EQUAL VIOLATIONS)
  message(FATAL_ERROR "expected ${VIOLATIONS} violation(s), the check reported ${n}")
endif()
if(VIOLATIONS EQUAL 0 AND NOT rc EQUAL 0)
  message(FATAL_ERROR "the check failed on a tree with no violation (rc ${rc})")
endif()
if(VIOLATIONS GREATER 0 AND rc EQUAL 0)
  message(FATAL_ERROR "the check passed a tree with ${VIOLATIONS} violation(s)")
endif()
string(REPLACE "|" ";" expected "${EXPECT}")
foreach(e ${expected})
  string(FIND "${text}" "layer violation: ${e}" at)
  if(at LESS 0)
    message(FATAL_ERROR "the check did not report: ${e}")
  endif()
endforeach()
