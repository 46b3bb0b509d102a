find_package(GTest REQUIRED)
find_package(TinyGLTF REQUIRED)  # test_exports reads the .glb back
include(GoogleTest)

# Where the shared real-sensor data would be (a fresh clone has none: those tests skip).
set(TERRASCOPE_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder with kitti-raw-0013/ and velodyne-pcap-mrpt/")

add_executable(terrascope_core_tests
  unit/test_flag_map.cpp
  unit/test_flag_map_shift.cpp
  unit/test_geodesy.cpp
  unit/test_pose.cpp
  unit/test_pose_sanity.cpp
  unit/test_lidar_odometry.cpp
  unit/test_kitti_odometry.cpp
  unit/test_pose_fusion.cpp
  unit/test_odometry_eval.cpp
  unit/test_tum_trajectory.cpp
  unit/test_bounded_queue.cpp
  unit/test_playback_pacer.cpp
  unit/test_drive_command.cpp
  unit/test_link_security.cpp
  unit/test_link_attacks.cpp
  unit/test_link_messages.cpp
  unit/test_camera_jpeg.cpp
  unit/test_live_link.cpp
  unit/test_text_formats.cpp
  unit/test_kitti_bad_input.cpp
  unit/test_kitti_sample.cpp
  unit/test_synthetic_drive.cpp
  support/synthetic_drive.cpp
  support/synthetic_scene.cpp
  unit/test_sim_world.cpp
  unit/test_sim_source.cpp
  unit/test_recording.cpp
  unit/test_source_registry.cpp
  unit/test_output_paths.cpp
  unit/test_outputs.cpp
  unit/test_exports.cpp
  unit/test_texture_exports.cpp
  unit/test_ground_mesh.cpp
  unit/test_ground_segmentation.cpp
  unit/test_ground_accuracy.cpp
  unit/test_terrain_builder.cpp
  unit/test_terrain_pipeline.cpp
  unit/test_map_store.cpp
  unit/test_texture_mapping.cpp
  support/texture_scene.cpp
  unit/test_nmea.cpp
  unit/test_pcap.cpp
  unit/test_replay_timing.cpp
  unit/test_power_loss.cpp
  unit/test_velodyne_decoder.cpp
  unit/test_velodyne_packet.cpp
  unit/test_velodyne_real_captures.cpp
)
target_link_libraries(terrascope_core_tests PRIVATE terrascope_core terrascope_sim GTest::gtest_main opencv_imgcodecs
  TinyGLTF::TinyGLTF SQLite::SQLite3 OpenSSL::Crypto)
target_compile_definitions(terrascope_core_tests PRIVATE TERRASCOPE_DATA_DIR="${TERRASCOPE_DATA_DIR}")
terrascope_set_warnings(terrascope_core_tests)
gtest_discover_tests(terrascope_core_tests DISCOVERY_TIMEOUT 60)

add_executable(terrascope_gpu_tests unit/test_gl_context.cpp unit/test_gl_texture_painter.cpp support/texture_scene.cpp)
target_link_libraries(terrascope_gpu_tests PRIVATE terrascope_gpu terrascope_core GTest::gtest_main)
terrascope_set_warnings(terrascope_gpu_tests)
gtest_discover_tests(terrascope_gpu_tests DISCOVERY_TIMEOUT 60)

if(TERRASCOPE_BUILD_UI)
  # The application under Xvfb (a real X server with Mesa GL: Qt's offscreen platform cannot
  # run a QOpenGLWidget). Each test gets its own server.
  find_program(XVFB_RUN xvfb-run REQUIRED)
  add_executable(terrascope_gui_tests gui/test_gui_playback.cpp)
  target_link_libraries(terrascope_gui_tests PRIVATE terrascope_ui GTest::gtest SQLite::SQLite3)
  set(gui_out ${CMAKE_CURRENT_BINARY_DIR}/gui_out)
  file(MAKE_DIRECTORY ${gui_out}/xdg)
  target_compile_definitions(terrascope_gui_tests PRIVATE TERRASCOPE_DATA_DIR="${TERRASCOPE_DATA_DIR}"
    TERRASCOPE_GUI_OUT="${gui_out}" TERRASCOPE_CLI="$<TARGET_FILE:terrascope-cli>"
    TERRASCOPE_SIM="$<TARGET_FILE:terrascope-sim>")
  add_dependencies(terrascope_gui_tests terrascope-cli terrascope-sim)
  terrascope_set_warnings(terrascope_gui_tests)
  # Scripted runs (--screenshot, --seek) always finish.
  add_test(NAME gui.scripted_runs_finish
    COMMAND ${CMAKE_COMMAND} -DGUI=$<TARGET_FILE:terrascope> -DCLI=$<TARGET_FILE:terrascope-cli>
            -DSIM=$<TARGET_FILE:terrascope-sim> -DXVFB=${XVFB_RUN} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/scripted_runs
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/scripted_runs.cmake)
  set_tests_properties(gui.scripted_runs_finish PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${gui_out}/xdg;QT_QPA_PLATFORM=xcb"
    TIMEOUT 900)
  foreach(test SimulatorRecordingPlaysToTheEndAndScrubsBack KittiSamplePlaysToTheEndAndScrubsBack
               TheViewAnswersInputDuringPlaybackAt8x
               AVelodyneCaptureWithoutNavigationPlaysAsSensorFrameSweeps AFolderThatIsNoLogIsRefusedAndWhatWasOpenStays
               TheSimulatedRobotDrivesByKeysAndStopsOnTheEmergencyStop AFrozenWindowStopsTheRobotByItsDeadMan
               TheCliAndTheApplicationChooseTheSameSourceForEachKindOfInput
               SessionMapsThatAKilledRunLeftAreRemovedAtTheNextStart TheSpeedBoxShowsTheSpeedAskedFor
               TheStatusBarSaysWhenPlaybackCannotKeepTheSpeed)
    add_test(NAME gui.${test}
      COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x800x24" $<TARGET_FILE:terrascope_gui_tests> --gtest_filter=GuiPlayback.${test})
    set_tests_properties(gui.${test} PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${gui_out}/xdg;QT_QPA_PLATFORM=xcb"
      SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" TIMEOUT 900)
  endforeach()
endif()

# The command-line tool end to end.
add_test(NAME cli.register
  COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:terrascope-cli> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_out
          -DDATA=${TERRASCOPE_DATA_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/register.cmake)

add_test(NAME cli.odometry
  COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:terrascope-cli> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_odometry_out
          -DDATA=${TERRASCOPE_DATA_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/odometry.cmake)

add_test(NAME cli.build
  COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:terrascope-cli> -DSIM=$<TARGET_FILE:terrascope-sim>
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_build_out -DDATA=${TERRASCOPE_DATA_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/build.cmake)

# The robot link on loopback (terrascope-sim serve → terrascope-cli live), each scenario on
# its own ports.
set(live_port 21100)
foreach(scenario loopback loss reorder outage restart replay)
  add_test(NAME cli.live.${scenario}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/live.sh $<TARGET_FILE:terrascope-cli> $<TARGET_FILE:terrascope-sim>
            ${CMAKE_CURRENT_BINARY_DIR}/cli_live_${scenario} ${scenario} ${live_port})
  set_tests_properties(cli.live.${scenario} PROPERTIES TIMEOUT 300)
  math(EXPR live_port "${live_port} + 10")
endforeach()

# The README's commands, every one of its sh blocks, run as written in a smoke mode (short
# drives, the application scripted under Xvfb; tests/readme/readme_smoke.sh says what changes).
if(TERRASCOPE_BUILD_UI)
  find_program(BASH bash REQUIRED)
  cmake_path(GET TERRASCOPE_DATA_DIR PARENT_PATH shared_root)  # the README's ../shared
  add_test(NAME readme.smoke
    COMMAND ${BASH} ${CMAKE_CURRENT_SOURCE_DIR}/readme/readme_smoke.sh ${PROJECT_SOURCE_DIR}/README.md
            ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:terrascope> ${shared_root} ${CMAKE_CURRENT_BINARY_DIR}/readme_smoke)
  set_tests_properties(readme.smoke PROPERTIES TIMEOUT 1200)
endif()

# Exit codes, usage errors with suggestions, and errors reported instead of aborts.
set(gui_program "")
if(TERRASCOPE_BUILD_UI)
  set(gui_program $<TARGET_FILE:terrascope>)
endif()
add_test(NAME cli.usage
  COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:terrascope-cli> -DSIM=$<TARGET_FILE:terrascope-sim> -DGUI=${gui_program}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_usage_out -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/usage.cmake)

add_test(NAME cli.outputs
  COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:terrascope-cli> -DSIM=$<TARGET_FILE:terrascope-sim>
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_outputs_out -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/outputs.cmake)

add_test(NAME cli.map
  COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:terrascope-cli> -DSIM=$<TARGET_FILE:terrascope-sim>
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_map_out -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/map.cmake)

# The layer check (cmake/CheckLayers.cmake): on the real tree, and on fixture trees each with
# deliberate violations it must report (tests/layers/).
add_test(NAME layers.tree COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
function(terrascope_layer_case name count)
  string(REPLACE ";" "|" expect "${ARGN}")
  add_test(NAME layers.fixture_${name}
    COMMAND ${CMAKE_COMMAND} -DCHECK=${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake
            -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layers/${name} -DVIOLATIONS=${count} "-DEXPECT=${expect}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/expect.cmake)
endfunction()
terrascope_layer_case(upward 1 [[core/geometry/pose.hpp: includes "core/store/map_store.hpp": geometry may use only base]])
terrascope_layer_case(gui_in_core 3
  [[core/terrain/flag_map.cpp: includes <QWidget>: terrain must not use Qt, VTK or GL]]
  [[core/terrain/flag_map.cpp: includes <vtkActor.h>: terrain must not use Qt, VTK or GL]]
  [[core/terrain/flag_map.cpp: includes <GL/gl.h>: terrain must not use Qt, VTK or GL]])
terrascope_layer_case(sim_outside 2
  [[gpu/painter.cpp: includes "sim/world.hpp": only app/, ui/ and tests/ may use sim/]]
  [[core/link/robot_link.cpp: includes "sim/sim_robot.hpp": only app/, ui/ and tests/ may use sim/]])
terrascope_layer_case(sideways 2
  [[core/export/terrain_exports.cpp: includes "core/store/map_store.hpp": export may use only terrain, sensors, geometry, base]]
  [[core/export/CMakeLists.txt: names terrascope_store]])
terrascope_layer_case(allowed 0)

add_subdirectory(fuzz)

if(TERRASCOPE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The terrain store's crash safety: the CLI in a child process, killed with SIGKILL.
add_executable(terrascope_store_tests unit/test_crash_safety.cpp unit/test_terrain_paging.cpp)
target_link_libraries(terrascope_store_tests PRIVATE terrascope_core terrascope_sim GTest::gtest_main)
target_compile_definitions(terrascope_store_tests PRIVATE TERRASCOPE_CLI="$<TARGET_FILE:terrascope-cli>")
add_dependencies(terrascope_store_tests terrascope-cli)
terrascope_set_warnings(terrascope_store_tests)
gtest_discover_tests(terrascope_store_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The long runs (label `long`), outside CI: `ctest --preset long` after the test command's build
# (docs/measurements.md has their numbers). The 30-minute soak of the terrain store's flat memory:
add_test(NAME long.soak
  COMMAND ${CMAKE_COMMAND} -E env TERRASCOPE_CLI=$<TARGET_FILE:terrascope-cli> TEXTURE=cpu SOAK_MAX_GROWTH_MB=64
          ${PROJECT_SOURCE_DIR}/scripts/soak.sh 1800 ${CMAKE_CURRENT_BINARY_DIR}/long_soak)
set_tests_properties(long.soak PROPERTIES LABELS long TIMEOUT 5400)

# ThreadSanitizer over the pipeline, the link and the playback session (builds build/tsan).
add_test(NAME long.tsan COMMAND ${PROJECT_SOURCE_DIR}/scripts/tsan_run.sh)
set_tests_properties(long.tsan PROPERTIES LABELS long TIMEOUT 7200)

# The Debian package (cpack, dpkg-deb).
if(TERRASCOPE_BUILD_UI)
  add_test(NAME package.deb
    COMMAND ${CMAKE_COMMAND} -DCPACK=${CMAKE_CPACK_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/package_out -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/package.cmake)
endif()
