add_executable(terrascope-cli terrascope_cli.cpp cli_register.cpp cli_eval_ground.cpp cli_eval_odometry.cpp cli_eval_texture.cpp cli_build.cpp cli_live.cpp
  cli_map.cpp)
target_link_libraries(terrascope-cli PRIVATE terrascope_core terrascope_sim terrascope_gpu CLI11::CLI11 nlohmann_json::nlohmann_json)
terrascope_set_warnings(terrascope-cli)

if(TERRASCOPE_BUILD_UI)
  add_executable(terrascope terrascope_main.cpp scripted_run.cpp)
  target_link_libraries(terrascope PRIVATE terrascope_core terrascope_ui CLI11::CLI11)
  terrascope_set_warnings(terrascope)
endif()

add_executable(terrascope-sim terrascope_sim.cpp)
target_link_libraries(terrascope-sim PRIVATE terrascope_core terrascope_sim CLI11::CLI11 opencv_imgcodecs)
terrascope_set_warnings(terrascope-sim)

install(TARGETS terrascope-cli terrascope-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TERRASCOPE_BUILD_UI)
  install(TARGETS terrascope RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
