# core/odometry: LiDAR odometry (deskew, point-to-point ICP on a local voxel map, adaptive
# threshold, degeneracy) and its fusion with GNSS, IMU and wheel odometry.
terrascope_add_part(odometry
  SOURCES
    gnss_from_ins.cpp
    lidar_odometry.cpp
    local_map.cpp
    navigated_source.cpp
    navigation_mode.cpp
    odometry_navigator.cpp
    point_icp.cpp
    pose_fusion.cpp
    se3.cpp
  PUBLIC Eigen3::Eigen)
