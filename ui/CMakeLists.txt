set(CMAKE_AUTOMOC ON)
# An explicit component list: a bare find_package(VTK) pulls in VTK's Qt5 module (docs/toolchain.md).
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel CommonExecutionModel FiltersSources
  RenderingCore RenderingOpenGL2 InteractionStyle RenderingFreeType RenderingUI)
find_package(Qt6 6.2 REQUIRED COMPONENTS Charts)

add_library(terrascope_ui
  main_window.cpp main_window.hpp
  vtk_view_widget.cpp vtk_view_widget.hpp
  terrain_scene.cpp terrain_scene.hpp
  playback_session.cpp playback_session.hpp
  telemetry_panel.cpp telemetry_panel.hpp
  camera_panel.cpp camera_panel.hpp
  stats_panel.cpp stats_panel.hpp
  link_panel.cpp link_panel.hpp
  robot_connection.cpp robot_connection.hpp
  session_maps.cpp session_maps.hpp)
add_library(terrascope::ui ALIAS terrascope_ui)
target_link_libraries(terrascope_ui PUBLIC terrascope_core terrascope_sim terrascope_gpu Qt6::Widgets Qt6::OpenGL Qt6::OpenGLWidgets Qt6::Charts
  ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS terrascope_ui MODULES ${VTK_LIBRARIES})
terrascope_set_warnings(terrascope_ui)
