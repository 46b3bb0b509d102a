# The three programs' exit codes and usage messages (README, "Exit codes"): 0 after --help, 2 for
# a usage error with a suggestion for a mistyped subcommand or option, 1 for a failure the
# program explains (here: `snapshot --out` naming a file), never an abort.
#   cmake -DCLI=… -DSIM=… -DGUI=… -DOUT=… -P usage.cmake
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})

function(expect_run rc_want pattern)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
  if(NOT rc STREQUAL "${rc_want}")
    message(FATAL_ERROR "${ARGN}: exit ${rc}, want ${rc_want}\nstdout: ${out}\nstderr: ${err}")
  endif()
  if(NOT "${out}${err}" MATCHES "${pattern}")
    message(FATAL_ERROR "${ARGN}: the output does not say '${pattern}'\nstdout: ${out}\nstderr: ${err}")
  endif()
endfunction()

foreach(program ${CLI} ${SIM})
  expect_run(0 "Usage:" ${program} --help)
endforeach()
expect_run(2 "bulid: did you mean build\\?" ${CLI} bulid drive)
expect_run(2 "--textur: did you mean --texture\\?" ${CLI} build --sim 1 --out ${OUT}/x --textur off)
expect_run(2 "recrod: did you mean record\\?" ${SIM} recrod --seconds 1)
expect_run(2 "--secnds: did you mean --seconds\\?" ${SIM} record --secnds 1 --out ${OUT}/rec)
expect_run(2 "--texture: bogus not in \\{auto,cpu,gl,off\\}" ${CLI} build --sim 1 --out ${OUT}/x --texture bogus)
if(GUI)
  expect_run(2 "--speeed: did you mean --speed\\?" ${GUI} --speeed 3)
endif()

# `snapshot --out` naming a file: the reason, exit 1, before any work (was an uncaught
# std::filesystem::filesystem_error, exit 134).
file(WRITE ${OUT}/summary.json "{}")
expect_run(1 "error: .*summary.json: a file, not a folder" ${SIM} snapshot --time 1 --out ${OUT}/summary.json)

# Every option that takes a time, a rate, a length or a speed names its unit in the help (and
# CLI11 shows its default beside it).
set(units "[Ss]econds|SECONDS|\\(s[;)]|milliseconds|Hz|per (second|minute)|metres|m/s|[Tt]imes")
function(expect_units)
  cmake_parse_arguments(arg "" "" "COMMAND;OPTIONS" ${ARGN})
  execute_process(COMMAND ${arg_COMMAND} --help RESULT_VARIABLE rc OUTPUT_VARIABLE help ERROR_VARIABLE err TIMEOUT 60)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${arg_COMMAND} --help: exit ${rc}\n${err}")
  endif()
  foreach(option ${arg_OPTIONS})
    # The option's entry: its line and the lines its description wraps onto.
    string(REGEX MATCH "\n  *${option} [^\n]*(\n        [ ]+[^- \n][^\n]*)*" entry "${help}")
    if(entry STREQUAL "")
      message(FATAL_ERROR "${arg_COMMAND} --help has no ${option}\n${help}")
    endif()
    if(NOT entry MATCHES "${units}")
      message(FATAL_ERROR "${arg_COMMAND} --help: ${option} names no unit:${entry}")
    endif()
  endforeach()
endfunction()
expect_units(COMMAND ${SIM} record OPTIONS --seconds --camera-rate --nav-glitches)
expect_units(COMMAND ${SIM} snapshot OPTIONS --time)
expect_units(COMMAND ${SIM} serve OPTIONS --seconds --camera-rate --delay-ms --outage-at --outage --restart-at)
expect_units(COMMAND ${SIM} replay OPTIONS --speed)
expect_units(COMMAND ${CLI} build OPTIONS --sim --voxel-size --rss-every --texture-versions --camera-rate --robot-speed)
expect_units(COMMAND ${CLI} register OPTIONS --sim --voxel-size)
expect_units(COMMAND ${CLI} live OPTIONS --seconds --idle-end --wait)
expect_units(COMMAND ${CLI} eval-ground OPTIONS --seconds)
expect_units(COMMAND ${CLI} eval-texture OPTIONS --seconds)
expect_units(COMMAND ${CLI} export OPTIONS --at)
if(GUI)
  expect_units(COMMAND ${GUI} OPTIONS --sim --live-seconds --speed --seek --watchdog)
endif()
