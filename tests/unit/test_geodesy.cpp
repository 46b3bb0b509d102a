// WGS84 geodetic → ECEF → ENU against hand-derived and published reference values.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/geometry/geodesy.hpp"

namespace terrascope {
namespace {

constexpr double kA = 6378137.0;
constexpr double kB = 6356752.314245;  // a·(1 − f), the polar radius

TEST(Geodesy, EcefOfCardinalPoints) {
  const Eigen::Vector3d equator = geodetic_to_ecef({0.0, 0.0, 0.0});
  EXPECT_NEAR(equator.x(), kA, 1e-6);
  EXPECT_NEAR(equator.y(), 0.0, 1e-6);
  EXPECT_NEAR(equator.z(), 0.0, 1e-6);
  const Eigen::Vector3d east = geodetic_to_ecef({0.0, 90.0, 100.0});
  EXPECT_NEAR(east.x(), 0.0, 1e-6);
  EXPECT_NEAR(east.y(), kA + 100.0, 1e-6);
  const Eigen::Vector3d pole = geodetic_to_ecef({90.0, 0.0, 0.0});
  EXPECT_NEAR(pole.z(), kB, 1e-5);
  EXPECT_NEAR(pole.x(), 0.0, 1e-6);
}

TEST(Geodesy, EnuOfSmallStepsAtTheEquator) {
  const LocalTangentPlane ltp({0.0, 0.0, 0.0});
  // Straight up: u = h.
  const Eigen::Vector3d up = ltp.to_enu({0.0, 0.0, 25.0});
  EXPECT_NEAR(up.x(), 0.0, 1e-9);
  EXPECT_NEAR(up.y(), 0.0, 1e-9);
  EXPECT_NEAR(up.z(), 25.0, 1e-9);
  // 0.001° east on the equator circle of radius a: e = a·sin(Δλ), u = a·(cos(Δλ) − 1).
  const double dl = 0.001 * std::numbers::pi / 180.0;
  const Eigen::Vector3d east = ltp.to_enu({0.0, 0.001, 0.0});
  EXPECT_NEAR(east.x(), kA * std::sin(dl), 1e-6);  // 111.3195 m
  EXPECT_NEAR(east.y(), 0.0, 1e-9);
  EXPECT_NEAR(east.z(), kA * (std::cos(dl) - 1.0), 1e-6);
}

TEST(Geodesy, MatterhornFromZermattMatchesThePublishedExample) {
  // MathWorks geodetic2enu documentation example (WGS84): Zermatt (46.017°, 7.750°, 1673 m)
  // to the Matterhorn (45.976°, 7.658°, 4531 m) is (−7134.8, −4556.3, 2852.4) m, given to 0.1 m.
  const LocalTangentPlane zermatt({46.017, 7.750, 1673.0});
  const Eigen::Vector3d enu = zermatt.to_enu({45.976, 7.658, 4531.0});
  EXPECT_NEAR(enu.x(), -7134.8, 0.06);
  EXPECT_NEAR(enu.y(), -4556.3, 0.06);
  EXPECT_NEAR(enu.z(), 2852.4, 0.06);
}

TEST(Geodesy, RoundTripsThroughEnu) {
  const LocalTangentPlane ltp({49.011, 8.4237, 115.0});  // Karlsruhe, near the KITTI drives
  for (const Eigen::Vector3d& enu : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(350.2, -1200.7, 12.3),
                                    Eigen::Vector3d(-5000, 5000, -30)}) {
    const Eigen::Vector3d back = ltp.to_enu(ltp.to_geodetic(enu));
    EXPECT_NEAR((back - enu).norm(), 0.0, 1e-6);
  }
  const Geodetic g = ecef_to_geodetic(geodetic_to_ecef({-33.9, 151.2, 58.0}));
  EXPECT_NEAR(g.lat_deg, -33.9, 1e-10);
  EXPECT_NEAR(g.lon_deg, 151.2, 1e-10);
  EXPECT_NEAR(g.alt_m, 58.0, 1e-6);
  const Geodetic pole = ecef_to_geodetic({0.0, 0.0, kB + 10.0});
  EXPECT_NEAR(pole.lat_deg, 90.0, 1e-9);
  EXPECT_NEAR(pole.alt_m, 10.0, 1e-6);
}

}  // namespace
}  // namespace terrascope
