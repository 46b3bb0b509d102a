# Fuzz targets for every parser (docs/style.md §9). With TERRASCOPE_BUILD_FUZZERS and clang they
# link libFuzzer (cmake --preset fuzz); otherwise they are linked with a replay driver and the
# test suite runs each on its seed corpus and then on 20,000 mutations of it (a brief,
# seeded fuzzing run: see replay_main.cpp).
set(TERRASCOPE_FUZZ_MUTATIONS 20000 CACHE STRING "Mutated inputs per fuzz target in the test suite")
set(TERRASCOPE_FUZZ_LONG_MUTATIONS 2000000 CACHE STRING "Mutated inputs per fuzz target in the long runs (label long)")
foreach(target oxts_line timestamp kitti_calib velodyne_bin velodyne_packet pcap nav_datagram robot_stream drive_command
               store_blob map_file camera_image link_recording link_session)
  if(TERRASCOPE_BUILD_FUZZERS)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    # The core libraries are instrumented by the fuzz preset's flags (coverage and both
    # sanitizers); the harness adds libFuzzer's main.
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(fuzz_${target} fuzz_${target}.cpp replay_main.cpp)
  endif()
  if(TERRASCOPE_SANITIZED_PARSERS)
    # The replays run on the sanitized twins of the parts (cmake/TerrascopeParts.cmake): an
    # overflow, a bad cast or an out-of-bounds read stops the test with the sanitizer's report.
    target_link_libraries(fuzz_${target} PRIVATE terrascope_store_san terrascope_link_san)
    target_compile_options(fuzz_${target} PRIVATE ${TERRASCOPE_SANITIZE_FLAGS})
  else()
    target_link_libraries(fuzz_${target} PRIVATE terrascope_core)
  endif()
  terrascope_set_warnings(fuzz_${target})
  if(TERRASCOPE_BUILD_FUZZERS)
    add_test(NAME fuzz.${target}.corpus
      COMMAND fuzz_${target} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    add_test(NAME fuzz.${target}.brief
      COMMAND fuzz_${target} -max_total_time=10 -rss_limit_mb=4096 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  else()
    # A whole map file per input (written, opened, verified) and a 1 MiB texture per blob cost
    # ~100 times a packet under the sanitizers (3 ms an input): a tenth of the mutations; a
    # link recording (two files written, indexed, played; 9 ms) a twentieth.
    set(mutations ${TERRASCOPE_FUZZ_MUTATIONS})
    if(target STREQUAL "map_file" OR target STREQUAL "store_blob")
      math(EXPR mutations "${TERRASCOPE_FUZZ_MUTATIONS} / 10")
    elseif(target STREQUAL "link_recording")
      math(EXPR mutations "${TERRASCOPE_FUZZ_MUTATIONS} / 20")
    endif()
    add_test(NAME fuzz.${target}.corpus
      COMMAND fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} --mutations ${mutations})
  endif()
  # Longer runs, outside CI (ctest --preset long): libFuzzer for 10 minutes a target, or the
  # replay driver a hundred times longer than in the suite.
  if(TERRASCOPE_BUILD_FUZZERS)
    add_test(NAME long.fuzz.${target}
      COMMAND fuzz_${target} -max_total_time=600 -rss_limit_mb=4096 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  else()
    add_test(NAME long.fuzz.${target}
      COMMAND fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} --mutations ${TERRASCOPE_FUZZ_LONG_MUTATIONS})
  endif()
  set_tests_properties(long.fuzz.${target} PROPERTIES LABELS long)
endforeach()

# Writes the seed corpora of fuzz_velodyne_packet and fuzz_pcap with our own encoder and pcap
# writer; run by hand after a format change: make_velodyne_seeds tests/fuzz/corpus
add_executable(make_velodyne_seeds make_velodyne_seeds.cpp)
target_link_libraries(make_velodyne_seeds PRIVATE terrascope_core)
terrascope_set_warnings(make_velodyne_seeds)

# Writes the seed corpora of fuzz_store_blob and fuzz_map_file with the store's own encoders and
# writer; run by hand after a format change: make_store_seeds tests/fuzz/corpus
add_executable(make_store_seeds make_store_seeds.cpp)
target_link_libraries(make_store_seeds PRIVATE terrascope_core)
terrascope_set_warnings(make_store_seeds)

# Writes the seed corpora of fuzz_camera_image and fuzz_link_recording (OpenCV's encoder, the
# simulator, our LinkRecorder); run by hand after a format change: make_link_seeds tests/fuzz/corpus
add_executable(make_link_seeds make_link_seeds.cpp)
target_link_libraries(make_link_seeds PRIVATE terrascope_core terrascope_sim opencv_imgcodecs)
terrascope_set_warnings(make_link_seeds)
