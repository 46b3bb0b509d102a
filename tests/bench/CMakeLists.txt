# Benchmarks against PCL and OctoMap. PCL's config hard-wires VTK's Qt5 module: Qt5 is
# disabled in the top-level file before this point, and the pcl_* targets are linked by name.
find_package(benchmark REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common octree filters)
find_package(octomap REQUIRED)

add_executable(terrascope_bench_registration bench_registration.cpp kitti_bench_data.cpp)
target_include_directories(terrascope_bench_registration PRIVATE ${PCL_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(terrascope_bench_registration PRIVATE
  terrascope_core terrascope_sim benchmark::benchmark pcl_common pcl_octree pcl_filters ${OCTOMAP_LIBRARIES})
target_compile_definitions(terrascope_bench_registration PRIVATE TERRASCOPE_DATA_DIR="${TERRASCOPE_DATA_DIR}")
terrascope_set_warnings(terrascope_bench_registration)
# PCL and OctoMap headers are not warning-clean under our flags.
target_compile_options(terrascope_bench_registration PRIVATE -Wno-conversion -Wno-sign-conversion -Wno-old-style-cast
  -Wno-shadow -Wno-double-promotion -Wno-pedantic -Wno-cast-align -Wno-overloaded-virtual)

# The benchmark binary must at least start and run one short repetition in the test suite
# (skips with a message when the KITTI sample is absent).
add_test(NAME bench.registration_smoke
  COMMAND terrascope_bench_registration --benchmark_filter=^ours/ --benchmark_min_time=0.01)
# Google Benchmark exits 0 even when the filter matches nothing: require the benchmark's line.
set_tests_properties(bench.registration_smoke PROPERTIES PASS_REGULAR_EXPRESSION "ours/real_time")

add_executable(terrascope_bench_sim bench_sim.cpp)
target_link_libraries(terrascope_bench_sim PRIVATE terrascope_core terrascope_sim benchmark::benchmark)
terrascope_set_warnings(terrascope_bench_sim)
add_test(NAME bench.sim_smoke COMMAND terrascope_bench_sim --benchmark_filter=lidar_rays --benchmark_min_time=0.01)
set_tests_properties(bench.sim_smoke PROPERTIES PASS_REGULAR_EXPRESSION "lidar_rays")

add_executable(terrascope_bench_terrain bench_terrain.cpp kitti_bench_data.cpp bench_main.cpp)
target_link_libraries(terrascope_bench_terrain PRIVATE terrascope_core terrascope_sim benchmark::benchmark)
target_compile_definitions(terrascope_bench_terrain PRIVATE TERRASCOPE_DATA_DIR="${TERRASCOPE_DATA_DIR}")
terrascope_set_warnings(terrascope_bench_terrain)
add_test(NAME bench.terrain_smoke COMMAND terrascope_bench_terrain --benchmark_filter=sim/paper --benchmark_min_time=0.01)
set_tests_properties(bench.terrain_smoke PROPERTIES PASS_REGULAR_EXPRESSION "terrain/sim/paper")

add_executable(terrascope_bench_texture bench_texture.cpp bench_main.cpp ../support/texture_scene.cpp)
target_link_libraries(terrascope_bench_texture PRIVATE terrascope_core terrascope_gpu benchmark::benchmark)
terrascope_set_warnings(terrascope_bench_texture)
add_test(NAME bench.texture_smoke COMMAND terrascope_bench_texture --benchmark_filter=/3views/ --benchmark_min_time=0.01)
set_tests_properties(bench.texture_smoke PROPERTIES PASS_REGULAR_EXPRESSION "texture/gl/3views/manual_time"
  FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")

add_executable(terrascope_bench_store bench_store.cpp bench_main.cpp)
target_link_libraries(terrascope_bench_store PRIVATE terrascope_core terrascope_sim benchmark::benchmark)
terrascope_set_warnings(terrascope_bench_store)
add_test(NAME bench.store_smoke COMMAND terrascope_bench_store --benchmark_min_time=0.01)
set_tests_properties(bench.store_smoke PROPERTIES PASS_REGULAR_EXPRESSION "store/terrain_at_t_3x3"
  FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")

if(TERRASCOPE_BUILD_UI)
  # Needs an X server for VTK's window (offscreen): the smoke test runs under Xvfb.
  add_executable(terrascope_bench_render bench_render.cpp bench_main.cpp)
  target_link_libraries(terrascope_bench_render PRIVATE terrascope_ui benchmark::benchmark)
  terrascope_set_warnings(terrascope_bench_render)
  add_test(NAME bench.render_smoke
    COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x800x24" $<TARGET_FILE:terrascope_bench_render>
            --benchmark_filter=color_mesh --benchmark_min_time=0.01)
  set_tests_properties(bench.render_smoke PROPERTIES PASS_REGULAR_EXPRESSION "render/color_mesh"
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")
endif()

add_executable(terrascope_bench_link bench_link.cpp)
target_link_libraries(terrascope_bench_link PRIVATE terrascope_core terrascope_sim benchmark::benchmark)
terrascope_set_warnings(terrascope_bench_link)
add_test(NAME bench.link_smoke COMMAND terrascope_bench_link --benchmark_filter=times/rate:10/sealed:1 --benchmark_min_time=0.01)
set_tests_properties(bench.link_smoke PROPERTIES PASS_REGULAR_EXPRESSION "link/receive_hdl32e_times/rate:10/sealed:1")

add_executable(terrascope_bench_odometry bench_odometry.cpp kitti_bench_data.cpp bench_main.cpp)
target_link_libraries(terrascope_bench_odometry PRIVATE terrascope_core benchmark::benchmark)
target_compile_definitions(terrascope_bench_odometry PRIVATE TERRASCOPE_DATA_DIR="${TERRASCOPE_DATA_DIR}")
terrascope_set_warnings(terrascope_bench_odometry)
add_test(NAME bench.odometry_smoke COMMAND terrascope_bench_odometry --benchmark_filter=plane --benchmark_min_time=0.01)
set_tests_properties(bench.odometry_smoke PROPERTIES PASS_REGULAR_EXPRESSION "odometry/kitti_hdl64e_sweep/plane|KITTI sample not found")
