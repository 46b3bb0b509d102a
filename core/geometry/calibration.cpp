#include "core/geometry/calibration.hpp"

#include <Eigen/SVD>

#include "core/base/error.hpp"

namespace terrascope {

std::optional<Eigen::Vector2d> CameraCalibration::project(const Eigen::Vector3d& p_lidar_m) const {
  const Eigen::Vector3d p_cam = T_cam_lidar * p_lidar_m;
  if (!(p_cam.z() > 1e-6)) return std::nullopt;
  const Eigen::Vector3d h = K * p_cam;
  const Eigen::Vector2d px(h.x() / h.z(), h.y() / h.z());
  // Pixel centres are at integer coordinates, so the image covers [-0.5, size - 0.5).
  if (!(px.x() >= -0.5 && px.x() < width_px - 0.5 && px.y() >= -0.5 && px.y() < height_px - 0.5)) {
    return std::nullopt;
  }
  return px;
}

Eigen::Matrix<double, 3, 4> CameraCalibration::projection_matrix() const {
  return K * T_cam_lidar.matrix().topRows<3>();
}

Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m, const std::string& what, double tolerance) {
  if (!m.allFinite()) throw CalibrationError(what + ": rotation has non-finite entries");
  const double err = (m.transpose() * m - Eigen::Matrix3d::Identity()).norm();
  if (err > tolerance || m.determinant() <= 0.0) {
    throw CalibrationError(what + ": not a rotation matrix (|RᵀR − I| = " + std::to_string(err) +
                           ", det = " + std::to_string(m.determinant()) + ")");
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

}  // namespace terrascope
