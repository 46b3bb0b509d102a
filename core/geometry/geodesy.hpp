#pragma once
// WGS84 geodetic <-> ECEF <-> local ENU (east, north, up) about a geodetic anchor.

#include <cmath>

#include <Eigen/Core>

namespace terrascope {

struct Geodetic {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;  // height above the WGS84 ellipsoid
};

// A place on Earth: finite, latitude within ±90°, longitude within ±180°, height between the
// deepest ocean floor and the edge of space (−12 km to 100 km).
inline bool on_earth(const Geodetic& g) {
  return std::abs(g.lat_deg) <= 90.0 && std::abs(g.lon_deg) <= 180.0 && g.alt_m >= -12'000.0 && g.alt_m <= 100'000.0;
}

namespace wgs84 {
inline constexpr double kSemiMajorAxis_m = 6378137.0;
inline constexpr double kFlattening = 1.0 / 298.257223563;
inline constexpr double kFirstEccentricitySq = kFlattening * (2.0 - kFlattening);
}  // namespace wgs84

Eigen::Vector3d geodetic_to_ecef(const Geodetic& g);
Geodetic ecef_to_geodetic(const Eigen::Vector3d& ecef_m);

// The local tangent plane at an anchor: the world frame of a map (docs/architecture.md §3).
class LocalTangentPlane {
 public:
  explicit LocalTangentPlane(const Geodetic& anchor);

  const Geodetic& anchor() const { return anchor_; }
  Eigen::Vector3d to_enu(const Geodetic& g) const;
  Geodetic to_geodetic(const Eigen::Vector3d& enu_m) const;

 private:
  Geodetic anchor_;
  Eigen::Vector3d anchor_ecef_m_;
  Eigen::Matrix3d R_enu_ecef_;  // rows: east, north, up unit vectors in ECEF
};

}  // namespace terrascope
