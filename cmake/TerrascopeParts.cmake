# The parts of core/ and who may use whom: the one table the build links by and the layer check
# (cmake/CheckLayers.cmake, test `layers.*`) checks against. A part may use only parts listed
# before it, and of those only the ones it names (and what they use in turn); core/ never uses
# Qt, VTK or GL. docs/architecture.md §2 draws this table.
set(TERRASCOPE_PARTS base geometry sensors odometry logs terrain store export link pipeline eval)

set(TERRASCOPE_USES_base "")               # errors, queues, text and time parsing, worker pool, memory
set(TERRASCOPE_USES_geometry base)         # voxel and node keys, geodesy, poses and trajectories, calibration
set(TERRASCOPE_USES_sensors geometry)      # sensor batches, Velodyne packets and decoding, NMEA
set(TERRASCOPE_USES_odometry sensors)      # LiDAR odometry (deskew, ICP on a local voxel map), fusion with GNSS/IMU
set(TERRASCOPE_USES_logs sensors)          # recorded logs: pcap files, KITTI raw drives
set(TERRASCOPE_USES_terrain sensors)       # flag map, registration, segmentation, PDB, MDB, TDB, occlusion
set(TERRASCOPE_USES_store terrain)         # the SQLite map file, its codecs, paging, terrain at time t
set(TERRASCOPE_USES_export terrain)        # PLY, glTF, OBJ, top views
set(TERRASCOPE_USES_link logs)             # sockets, the robot link and its streams, commands, recordings
set(TERRASCOPE_USES_pipeline store export link odometry)  # the threaded pipeline, its stages, sources, map exports, summaries
set(TERRASCOPE_USES_eval terrain)          # ground and texture evaluation against a ground truth

# The folders beside core/ that the check knows: what of core/ (and each other) they may use.
# app/, ui/ and tests/ may use everything; only they may use sim/.
set(TERRASCOPE_OUTER gpu sim)
set(TERRASCOPE_USES_gpu terrain)           # the GL texture painter behind core's TexturePainter
set(TERRASCOPE_USES_sim link)              # the simulated world, robot and sensors

# Headers core/, gpu/'s users and sim/ must never include: the GUI and GL live in ui/ and gpu/.
set(TERRASCOPE_FORBIDDEN_IN_CORE "^<(Q[A-Za-z]*|Qt[A-Za-z]*/.*|vtk.*|GL/.*|GLES.*|EGL/.*|GLFW/.*|epoxy/.*)>$")

# The parts a part may use: its own uses and theirs, recursively. Sets `out` in the caller.
function(terrascope_part_closure part out)
  set(seen "")
  set(pending ${TERRASCOPE_USES_${part}})
  while(pending)
    list(POP_FRONT pending p)
    if(NOT p IN_LIST seen)
      list(APPEND seen ${p})
      list(APPEND pending ${TERRASCOPE_USES_${p}})
    endif()
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

# A part's library, terrascope_<part> (alias terrascope::<part>), linked PUBLIC to the parts the
# table lets it use. Usage: terrascope_add_part(NAME SOURCES … [PUBLIC libs…] [PRIVATE libs…])
function(terrascope_add_part name)
  cmake_parse_arguments(PART "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  if(NOT name IN_LIST TERRASCOPE_PARTS AND NOT name IN_LIST TERRASCOPE_OUTER)
    message(FATAL_ERROR "terrascope_add_part(${name}): not a part of cmake/TerrascopeParts.cmake")
  endif()
  add_library(terrascope_${name} STATIC ${PART_SOURCES})
  add_library(terrascope::${name} ALIAS terrascope_${name})
  target_include_directories(terrascope_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  set(uses "")
  foreach(p ${TERRASCOPE_USES_${name}})
    list(APPEND uses terrascope_${p})
  endforeach()
  target_link_libraries(terrascope_${name} PUBLIC ${uses} ${PART_PUBLIC} PRIVATE ${PART_PRIVATE})
  terrascope_set_warnings(terrascope_${name})
  if(TERRASCOPE_SANITIZED_PARSERS AND name IN_LIST TERRASCOPE_SANITIZED_PARTS)
    terrascope_add_sanitized_twin(${name} SOURCES ${PART_SOURCES} PUBLIC ${PART_PUBLIC} PRIVATE ${PART_PRIVATE})
  endif()
endfunction()

# The parts the fuzz targets reach (every decoder, reader, codec and the store's blob decoding
# with what they stand on) and their sanitized twins, terrascope_<part>_san: the same sources and
# table, built with AddressSanitizer and UBSan that stops at the first report. What links a twin
# is linked with both sanitizers too.
set(TERRASCOPE_SANITIZED_PARTS base geometry sensors logs terrain store link)
# GCC leaves float-cast-overflow out of "undefined": named here.
set(TERRASCOPE_SANITIZE_FLAGS -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer)
function(terrascope_add_sanitized_twin name)
  cmake_parse_arguments(PART "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(terrascope_${name}_san STATIC ${PART_SOURCES})
  target_include_directories(terrascope_${name}_san PUBLIC ${PROJECT_SOURCE_DIR})
  set(uses "")
  foreach(p ${TERRASCOPE_USES_${name}})
    list(APPEND uses terrascope_${p}_san)
  endforeach()
  target_link_libraries(terrascope_${name}_san PUBLIC ${uses} ${PART_PUBLIC} PRIVATE ${PART_PRIVATE})
  target_compile_options(terrascope_${name}_san PRIVATE ${TERRASCOPE_SANITIZE_FLAGS})
  target_link_options(terrascope_${name}_san INTERFACE ${TERRASCOPE_SANITIZE_FLAGS})
  # No warning flags: the part's own build checks the same sources (and GCC 12 warns falsely
  # about some sanitized code at -O2).
endfunction()
