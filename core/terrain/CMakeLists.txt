# core/terrain: The terrain algorithms: flag map (Eq. 2), registration, ground segmentation, PDB, MDB, TDB, occlusion, the CPU texture painter (Eq. 3), terrain builder.
terrascope_add_part(terrain
  SOURCES
    flag_map.cpp
    ground_mesh.cpp
    ground_segmentation.cpp
    ground_segmentation_local.cpp
    image_colorizer.cpp
    node_texture.cpp
    occlusion_scene.cpp
    registration.cpp
    terrain_builder.cpp
    terrain_delta.cpp
    texture_job.cpp
    texture_job_inputs.cpp
    texture_painter_cpu.cpp
    voxel_map.cpp
  PRIVATE opencv_imgproc embree)
