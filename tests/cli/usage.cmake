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
expect_run(1 "error: .*summary.json: cannot create the output folder" ${SIM} snapshot --time 1 --out ${OUT}/summary.json)
