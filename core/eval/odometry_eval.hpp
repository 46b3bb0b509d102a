#pragma once
// A trajectory scored against the truth the way the KITTI odometry benchmark scores it (Geiger
// et al., CVPR 2012, its devkit's evaluate_odometry): from every 10th pose, the first pose at
// least L metres further along the true path, for L in `lengths_m`; the error of the estimated
// motion between the two, (T_true_i⁻¹ T_true_j)⁻¹ (T_est_i⁻¹ T_est_j), its translation as a
// percentage of L and its rotation angle per 100 m; averaged over all such segments. With the
// absolute errors (position against the truth at each pose, in the world frame) beside them.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

namespace terrascope {

struct OdometryScores {
  std::size_t poses = 0;
  double path_m = 0.0;
  std::size_t segments = 0;
  double translation_percent = 0.0;       // mean over the segments
  double rotation_deg_per_100m = 0.0;
  double worst_position_m = 0.0;          // |p_est − p_true| over all poses
  double worst_horizontal_m = 0.0;
  double worst_horizontal_first_half_m = 0.0;   // of the poses in the first half of the drive (time)
  double worst_horizontal_second_half_m = 0.0;
  double rms_horizontal_m = 0.0;
  double end_position_m = 0.0;
};

// `estimated` and `truth` are the same poses' (same length, same order), T_world_lidar.
OdometryScores score_odometry(const std::vector<Eigen::Isometry3d>& estimated, const std::vector<Eigen::Isometry3d>& truth,
                              const std::vector<double>& lengths_m = {100.0, 200.0, 300.0, 400.0}, std::size_t step = 10);

}  // namespace terrascope
