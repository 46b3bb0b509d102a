#include "core/geometry/geodesy.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace terrascope {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Prime vertical radius of curvature for the sine of the geodetic latitude.
double prime_vertical_radius(double sin_lat) {
  return wgs84::kSemiMajorAxis_m / std::sqrt(1.0 - wgs84::kFirstEccentricitySq * sin_lat * sin_lat);
}

}  // namespace

Eigen::Vector3d geodetic_to_ecef(const Geodetic& g) {
  const double lat = g.lat_deg * kDegToRad;
  const double lon = g.lon_deg * kDegToRad;
  const double sin_lat = std::sin(lat);
  const double cos_lat = std::cos(lat);
  const double n = prime_vertical_radius(sin_lat);
  return {(n + g.alt_m) * cos_lat * std::cos(lon), (n + g.alt_m) * cos_lat * std::sin(lon),
          (n * (1.0 - wgs84::kFirstEccentricitySq) + g.alt_m) * sin_lat};
}

Geodetic ecef_to_geodetic(const Eigen::Vector3d& ecef_m) {
  // Fixed-point iteration on latitude (converges to < 1e-14 rad in a few steps near the
  // Earth's surface); the height formula has no 1/cos(lat), so it holds at the poles too.
  const double p = std::hypot(ecef_m.x(), ecef_m.y());
  const double z = ecef_m.z();
  const double lon = std::atan2(ecef_m.y(), ecef_m.x());
  double lat = std::atan2(z, p * (1.0 - wgs84::kFirstEccentricitySq));
  for (int i = 0; i < 16; ++i) {
    const double sin_lat = std::sin(lat);
    const double n = prime_vertical_radius(sin_lat);
    const double next = std::atan2(z + wgs84::kFirstEccentricitySq * n * sin_lat, p);
    const bool converged = std::abs(next - lat) < 1e-15;
    lat = next;
    if (converged) break;
  }
  const double sin_lat = std::sin(lat);
  const double alt = p * std::cos(lat) + z * sin_lat -
                     wgs84::kSemiMajorAxis_m *
                         std::sqrt(1.0 - wgs84::kFirstEccentricitySq * sin_lat * sin_lat);
  return {lat / kDegToRad, lon / kDegToRad, alt};
}

LocalTangentPlane::LocalTangentPlane(const Geodetic& anchor)
    : anchor_(anchor), anchor_ecef_m_(geodetic_to_ecef(anchor)) {
  const double lat = anchor.lat_deg * kDegToRad;
  const double lon = anchor.lon_deg * kDegToRad;
  const double sl = std::sin(lat);
  const double cl = std::cos(lat);
  const double so = std::sin(lon);
  const double co = std::cos(lon);
  R_enu_ecef_ << -so, co, 0.0,  //
      -sl * co, -sl * so, cl,   //
      cl * co, cl * so, sl;
}

Eigen::Vector3d LocalTangentPlane::to_enu(const Geodetic& g) const {
  return R_enu_ecef_ * (geodetic_to_ecef(g) - anchor_ecef_m_);
}

Geodetic LocalTangentPlane::to_geodetic(const Eigen::Vector3d& enu_m) const {
  return ecef_to_geodetic(anchor_ecef_m_ + R_enu_ecef_.transpose() * enu_m);
}

}  // namespace terrascope
