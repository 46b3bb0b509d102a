# Debian's tinygltf is a shared library built with its stb image support (README.Debian).
find_package(TinyGLTF REQUIRED)
find_package(tomlplusplus REQUIRED)  # robot profiles

add_library(terrascope_core
  allocator_tuning.cpp
  batch_source.hpp
  build_summary.cpp
  calibration.cpp
  command_sender.cpp
  drive_command.cpp
  error.cpp
  flag_map.cpp
  ground_mesh.cpp
  ground_eval.cpp
  ground_segmentation.cpp
  geodesy.cpp
  gltf_export.cpp
  image_colorizer.cpp
  kitti_calibration.cpp
  kitti_oxts.cpp
  kitti_raw_reader.cpp
  kitti_raw_writer.cpp
  link_faults.cpp
  link_health.cpp
  link_recording.cpp
  live_batch_assembler.cpp
  live_source.cpp
  map_store.cpp
  nav_datagram.cpp
  nmea.cpp
  occlusion_scene.cpp
  node_texture.cpp
  obj_export.cpp
  pcap_reader.cpp
  pcap_writer.cpp
  velodyne_pcap_source.cpp
  terrain_exports.cpp
  playback_pacer.cpp
  ply_writer.cpp
  pose.cpp
  process_memory.cpp
  pose_sanity.cpp
  registration.cpp
  registration_run.cpp
  rmc_navigation.cpp
  robot_link.cpp
  robot_profile.cpp
  robot_stream.cpp
  run_summary.cpp
  store_codec.cpp
  sim/materials.cpp
  sim/nav_sim.cpp
  sim/route.cpp
  sim/sim_camera.cpp
  sim/sim_lidar.cpp
  sim/sim_rig.cpp
  sim/sim_robot.cpp
  sim/sim_source.cpp
  sim/vehicle.cpp
  sim/world.cpp
  sim/world_layout.cpp
  terrain_pager.cpp
  terrain_pipeline.cpp
  terrain_ply.cpp
  terrain_at_time.cpp
  terrain_builder.cpp
  terrain_delta.cpp
  socket_address.cpp
  tcp_socket.cpp
  text_parse.cpp
  texture_eval.cpp
  texture_image.cpp
  texture_job.cpp
  texture_painter_cpu.cpp
  timestamp.cpp
  top_view.cpp
  velodyne_decoder.cpp
  udp_socket.cpp
  velodyne_packet.cpp
  voxel_map.cpp
  worker_pool.cpp
)
add_library(terrascope::core ALIAS terrascope_core)
target_include_directories(terrascope_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(terrascope_core
  PUBLIC Eigen3::Eigen opencv_core Threads::Threads
  PRIVATE opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json embree PkgConfig::PCAP TinyGLTF::TinyGLTF SQLite::SQLite3 PkgConfig::ZSTD
  OpenSSL::Crypto tomlplusplus::tomlplusplus)
terrascope_set_warnings(terrascope_core)
