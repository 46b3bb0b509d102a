# Outputs are checked before any work and never mixed (core/base/output_paths.hpp): a non-empty
# --out is refused unless --force, which replaces an earlier run's outputs; nothing is written
# into the input; an output that cannot be written stops the run before the work.
#   cmake -DCLI=… -DSIM=… -DOUT=… -P outputs.cmake
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${SIM} record --seconds 1 --camera-rate 2 --out ${OUT}/rec RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "record: ${rc}")
endif()

function(expect_refused pattern)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
  if(NOT rc EQUAL 1 OR NOT err MATCHES "${pattern}")
    message(FATAL_ERROR "${ARGN}: exit ${rc}, want 1 and '${pattern}'\nstdout: ${out}\nstderr: ${err}")
  endif()
  # Refused before the work: no batch line, no summary.
  if(out MATCHES "batch +0|voxels registered")
    message(FATAL_ERROR "${ARGN}: the work ran before the refusal\n${out}")
  endif()
endfunction()

# A first build, then the same folder again: refused, and the folder as it was.
execute_process(COMMAND ${CLI} build ${OUT}/rec --out ${OUT}/b --texture cpu -q RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "first build: ${rc}")
endif()
file(GLOB_RECURSE before RELATIVE ${OUT}/b ${OUT}/b/*)
file(WRITE ${OUT}/b/textures/stale.jpg "an earlier run's texture")
file(WRITE ${OUT}/b/notes.txt "the user's")
expect_refused("b: not empty" ${CLI} build ${OUT}/rec --out ${OUT}/b --texture off)
if(NOT EXISTS ${OUT}/b/textures/stale.jpg)
  message(FATAL_ERROR "a refused build changed its --out")
endif()
# --force: the earlier outputs go (the stale texture too), the user's file stays.
execute_process(COMMAND ${CLI} build ${OUT}/rec --out ${OUT}/b --texture off --force -q RESULT_VARIABLE rc OUTPUT_QUIET
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR EXISTS ${OUT}/b/textures OR NOT EXISTS ${OUT}/b/notes.txt OR NOT EXISTS ${OUT}/b/voxels.ply)
  message(FATAL_ERROR "build --force: rc ${rc}, textures/ left: the outputs mixed\n${err}")
endif()

# Into the input; a file where the folder is meant; a folder where a file is meant.
expect_refused("inside the input" ${CLI} build ${OUT}/rec --out ${OUT}/rec)
expect_refused("inside the input" ${CLI} build ${OUT}/rec --out ${OUT}/rec/exports)
file(WRITE ${OUT}/top.png "")
expect_refused("top.png: a file, not a folder" ${CLI} build ${OUT}/rec --out ${OUT}/top.png)
file(MAKE_DIRECTORY ${OUT}/json-folder)
expect_refused("json-folder: a folder, not a file" ${CLI} register ${OUT}/rec --json ${OUT}/json-folder)
expect_refused("json-folder: a folder, not a file" ${CLI} build ${OUT}/rec --out ${OUT}/c --top-view ${OUT}/json-folder)

# export: the same policy for its folder.
execute_process(COMMAND ${CLI} build ${OUT}/rec --map ${OUT}/m.terrain --texture off -q RESULT_VARIABLE rc OUTPUT_QUIET)
expect_refused("b: not empty" ${CLI} export ${OUT}/m.terrain --out ${OUT}/b)
execute_process(COMMAND ${CLI} export ${OUT}/m.terrain --out ${OUT}/b --force RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "export --force: ${rc} ${err}")
endif()

# terrascope-sim: snapshot's folder by the same policy (its camera PNGs replaced with --force,
# the rest kept), record's --pcap checked before the drive.
expect_refused("b: not empty" ${SIM} snapshot --time 1 --out ${OUT}/b)
execute_process(COMMAND ${SIM} snapshot --time 1 --out ${OUT}/b --force RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/b/image_00.png OR NOT EXISTS ${OUT}/b/notes.txt)
  message(FATAL_ERROR "snapshot --force: rc ${rc}, image_00.png or the user's notes.txt missing\n${err}")
endif()
expect_refused("json-folder: a folder, not a file" ${SIM} record --seconds 1 --out ${OUT}/rec2 --pcap ${OUT}/json-folder)
if(EXISTS ${OUT}/rec2)
  message(FATAL_ERROR "record wrote its log although its --pcap could not be written")
endif()
