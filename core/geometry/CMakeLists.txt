# core/geometry: Voxel and node keys, geodesy (WGS84 ↔ ENU), poses and the trajectory (Eq. 1), pose sanity, calibration.
terrascope_add_part(geometry
  SOURCES
    calibration.cpp
    geodesy.cpp
    pose.cpp
    pose_sanity.cpp
    nav_sample.hpp
    node_key.hpp
    voxel_key.hpp
  PUBLIC Eigen3::Eigen)
