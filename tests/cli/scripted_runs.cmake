# Scripted runs of the application always finish (each bounded here by a timeout, so that a
# hang fails the test instead of stalling it): a map file plays to its end and saves; a seek past
# the end of a capture clamps to the end and says so; a map file seeks like a log.
#   cmake -DGUI=… -DCLI=… -DSIM=… -DXVFB=… -DOUT=… -P scripted_runs.cmake
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${SIM} record --seconds 2 --camera-rate 1 --out ${OUT}/rec --pcap ${OUT}/rec.pcap
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "record: ${rc}")
endif()
execute_process(COMMAND ${CLI} build ${OUT}/rec --map ${OUT}/rec.terrain --texture off -q RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "build --map: ${rc}")
endif()

# Runs the application on `input` with a screenshot into ${OUT}/<name>.png; sets `said` (stdout
# and stderr) in the caller.
function(scripted name input)
  execute_process(COMMAND ${XVFB} -a -s "-screen 0 1280x800x24" ${GUI} ${input} --screenshot ${OUT}/${name}.png ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 240)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/${name}.png)
    message(FATAL_ERROR "${name}: ${input} ${ARGN}: exit '${rc}' (a timeout: the run hung), no screenshot\n${out}\n${err}")
  endif()
  set(said "${out}${err}" PARENT_SCOPE)
endfunction()

# The last "shown: batch N" line of `said`, into `last` in the caller.
function(last_shown said)
  string(REGEX MATCHALL "shown: batch [0-9]+" shown "${said}")
  list(GET shown -1 line)
  set(last "${line}" PARENT_SCOPE)
endfunction()

scripted(map ${OUT}/rec.terrain --speed 8)
last_shown("${said}")
if(NOT last STREQUAL "shown: batch 19")
  message(FATAL_ERROR "map: the screenshot shows '${last}', not the map's last batch (19)\n${said}")
endif()

scripted(capture_past_end ${OUT}/rec.pcap --seek 9)
if(NOT said MATCHES "--seek 9.00 s is past the end of the log \\(2.00 s\\): showing the end")
  message(FATAL_ERROR "capture --seek 9: no word of the clamp\n${said}")
endif()

scripted(map_seek ${OUT}/rec.terrain --seek 1)
last_shown("${said}")
# 1 s into a map of batches 0.1 s apart: batch 9 or 10 (the newest stamped by then), not the end.
if(NOT last MATCHES "shown: batch (9|10)$")
  message(FATAL_ERROR "map --seek 1: the screenshot shows '${last}'\n${said}")
endif()
