#include "core/eval/odometry_eval.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace terrascope {

OdometryScores score_odometry(const std::vector<Eigen::Isometry3d>& estimated, const std::vector<Eigen::Isometry3d>& truth,
                              const std::vector<double>& lengths_m, std::size_t step) {
  OdometryScores s;
  const std::size_t n = std::min(estimated.size(), truth.size());
  s.poses = n;
  if (n == 0) return s;
  // The distance along the true path to each pose.
  std::vector<double> along(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) along[i] = along[i - 1] + (truth[i].translation() - truth[i - 1].translation()).norm();
  s.path_m = along.back();
  double t_sum = 0.0, r_sum = 0.0;
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(1, step)) {
    for (const double L : lengths_m) {
      const auto it = std::lower_bound(along.begin() + static_cast<std::ptrdiff_t>(i), along.end(), along[i] + L);
      if (it == along.end()) continue;
      const std::size_t j = static_cast<std::size_t>(it - along.begin());
      const Eigen::Isometry3d dt = truth[i].inverse() * truth[j];
      const Eigen::Isometry3d de = estimated[i].inverse() * estimated[j];
      const Eigen::Isometry3d err = dt.inverse() * de;
      t_sum += err.translation().norm() / L;
      r_sum += Eigen::AngleAxisd(err.linear()).angle() / L;
      ++s.segments;
    }
  }
  if (s.segments > 0) {
    s.translation_percent = 100.0 * t_sum / static_cast<double>(s.segments);
    s.rotation_deg_per_100m = 100.0 * r_sum / static_cast<double>(s.segments) * 180.0 / std::numbers::pi;
  }
  double sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = estimated[i].translation() - truth[i].translation();
    const double h = d.head<2>().norm();
    s.worst_position_m = std::max(s.worst_position_m, d.norm());
    s.worst_horizontal_m = std::max(s.worst_horizontal_m, h);
    double& half = 2 * i < n ? s.worst_horizontal_first_half_m : s.worst_horizontal_second_half_m;
    half = std::max(half, h);
    sq += h * h;
  }
  s.rms_horizontal_m = std::sqrt(sq / static_cast<double>(n));
  s.end_position_m = (estimated[n - 1].translation() - truth[n - 1].translation()).norm();
  return s;
}

}  // namespace terrascope
