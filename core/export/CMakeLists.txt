# core/export: Terrain exports: PLY, glTF, OBJ, top views and their shared colours.
terrascope_add_part(export
  SOURCES
    gltf_export.cpp
    obj_export.cpp
    ply_writer.cpp
    terrain_exports.cpp
    terrain_ply.cpp
    texture_image.cpp
    top_view.cpp
    tum_trajectory.cpp
    export_colors.hpp
  PRIVATE opencv_imgproc opencv_imgcodecs TinyGLTF::TinyGLTF)
