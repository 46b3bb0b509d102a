#pragma once
// Rigid motions as 6-vectors ξ = (v, ω) — translation part first — and back: the exponential and
// logarithm of SE(3), for the odometry's updates, its constant-velocity model and its deskewing.

#include <Eigen/Geometry>

namespace terrascope::odometry {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// [w]×: the matrix of the cross product w × ·.
inline Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}

Eigen::Isometry3d exp_se3(const Vector6d& xi);
Vector6d log_se3(const Eigen::Isometry3d& T);

}  // namespace terrascope::odometry
