# `--navigation` and `--trajectory` end to end: the simulated robot registered by LiDAR odometry
# alone, its TUM file read back line by line; a capture without navigation refused with exit 2
# when the INS is asked for, and mapped by the odometry when it is not.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})

execute_process(COMMAND ${CLI} register --sim 2 --navigation lidar --trajectory ${OUT}/lidar.tum -q
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "register --navigation lidar failed (${rc}): ${out} ${err}")
endif()
if(NOT out MATCHES "navigation: lidar; odometry: 20 sweeps, 20 registered")
  message(FATAL_ERROR "the odometry's counts are not in the output: ${out}")
endif()
file(STRINGS ${OUT}/lidar.tum lines)
set(num "[0-9]+\\.[0-9]+")  # CMake's regular expressions have no {n}
set(poses 0)
set(saw_anchor OFF)
set(saw_placed OFF)
foreach(line IN LISTS lines)
  if(line MATCHES "^# anchor: latitude [0-9.]+ deg, longitude [0-9.]+ deg")
    set(saw_anchor ON)
  elseif(line MATCHES "^# placed by: lidar 20$")
    set(saw_placed ON)
  elseif(line MATCHES "^#")
  elseif(line MATCHES "^${num}( -?${num})( -?${num})( -?${num})( -?${num})( -?${num})( -?${num}) ${num}$")
    # t x y z qx qy qz qw, qw never negative.
    math(EXPR poses "${poses} + 1")
  else()
    message(FATAL_ERROR "not a TUM line: '${line}'")
  endif()
endforeach()
if(NOT poses EQUAL 20 OR NOT saw_anchor OR NOT saw_placed)
  message(FATAL_ERROR "${poses} poses (20 expected), anchor ${saw_anchor}, placed-by ${saw_placed}: ${lines}")
endif()

# The simulator has an INS: auto keeps it, and says nothing of odometry.
execute_process(COMMAND ${CLI} register --sim 1 --trajectory ${OUT}/auto.tum -q
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
file(READ ${OUT}/auto.tum auto_tum)
if(NOT rc EQUAL 0 OR out MATCHES "odometry:" OR NOT auto_tum MATCHES "# placed by: ins 10")
  message(FATAL_ERROR "auto on the simulator (${rc}): ${out} ${err} ${auto_tum}")
endif()

# A capture without position packets.
set(capture ${DATA}/velodyne-pcap-mrpt/sample_velodyne_hdl32.pcap)
if(NOT EXISTS ${capture})
  message(STATUS "skipped the capture part: ${capture} is not there")
  return()
endif()
execute_process(COMMAND ${CLI} build ${capture} --out ${OUT}/ins --navigation ins -q
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--navigation ins: the source has no navigation")
  message(FATAL_ERROR "--navigation ins on a capture without navigation: exit ${rc} (2 expected): ${err}")
endif()
execute_process(COMMAND ${CLI} build ${capture} --out ${OUT}/auto -q
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "placed by: ins 0, lidar odometry 4, fused 0 batches")
  message(FATAL_ERROR "auto on the HDL-32E capture (${rc}): ${out} ${err}")
endif()
string(REGEX MATCH "([0-9]+) voxels registered" m "${out}")
if(CMAKE_MATCH_1 LESS 40000)
  message(FATAL_ERROR "the capture mapped ${CMAKE_MATCH_1} voxels (44,983 measured)")
endif()
