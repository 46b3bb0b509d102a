#include "core/odometry/se3.hpp"

#include <cmath>

namespace terrascope::odometry {
namespace {

// The coefficients of V = I + b·W + c·W² (W = [ω]×, θ = |ω|), with their series near θ = 0.
void v_coefficients(double theta, double& b, double& c) {
  if (theta < 1e-5) {
    b = 0.5 - theta * theta / 24.0;
    c = 1.0 / 6.0 - theta * theta / 120.0;
    return;
  }
  const double t2 = theta * theta;
  b = (1.0 - std::cos(theta)) / t2;
  c = (theta - std::sin(theta)) / (t2 * theta);
}

}  // namespace

Eigen::Isometry3d exp_se3(const Vector6d& xi) {
  const Eigen::Vector3d v = xi.head<3>();
  const Eigen::Vector3d w = xi.tail<3>();
  const double theta = w.norm();
  const Eigen::Matrix3d W = hat(w);
  double b = 0.0, c = 0.0;
  v_coefficients(theta, b, c);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = theta < 1e-12 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() + W)
                             : Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
  T.translation() = (Eigen::Matrix3d::Identity() + b * W + c * W * W) * v;
  return T;
}

Vector6d log_se3(const Eigen::Isometry3d& T) {
  const Eigen::AngleAxisd aa(T.linear());
  const double theta = aa.angle();
  const Eigen::Vector3d w = aa.axis() * theta;
  const Eigen::Matrix3d W = hat(w);
  double b = 0.0, c = 0.0;
  v_coefficients(theta, b, c);
  const Eigen::Matrix3d V = Eigen::Matrix3d::Identity() + b * W + c * W * W;
  Vector6d xi;
  xi.head<3>() = V.inverse() * T.translation();
  xi.tail<3>() = w;
  return xi;
}

}  // namespace terrascope::odometry
