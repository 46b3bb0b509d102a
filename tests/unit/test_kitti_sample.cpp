// The real KITTI raw sample (drive 0013, frames 0–49), when ../shared/data has it.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/geometry/geodesy.hpp"
#include "core/logs/kitti_raw_reader.hpp"
#include "core/logs/kitti_oxts.hpp"
#include "core/geometry/pose.hpp"
#include "test_data.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

TEST(KittiSample, HasFiftyFramesInTimeOrder) {
  TERRASCOPE_REQUIRE_KITTI(drive);
  KittiRawReader reader(drive, {.load_images = false});
  ASSERT_EQ(reader.size(), 50u);
  // First line of velodyne_points/timestamps.txt: 2011-09-26 13:10:51.158069617
  // = 1316995200 s (the date) + 47451 s (13:10:51) + 0.158069617 s.
  EXPECT_EQ(reader.stamp_ns(0), (1'316'995'200LL + 47'451LL) * 1'000'000'000LL + 158'069'617LL);
  for (std::size_t i = 1; i < reader.size(); ++i) {
    const std::int64_t dt = reader.stamp_ns(i) - reader.stamp_ns(i - 1);
    EXPECT_GT(dt, 103'000'000);  // SOURCE.md: 0.1035–0.1036 s
    EXPECT_LT(dt, 104'000'000);
  }
  EXPECT_EQ(reader.diagnostics().total(), 0u);
}

TEST(KittiSample, PointCountsMatchTheBinFileSizes) {
  TERRASCOPE_REQUIRE_KITTI(drive);
  KittiRawReader reader(drive, {.load_images = false});
  std::uintmax_t total = 0;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const std::uintmax_t bytes = fs::file_size(reader.bin_path(i));
    const SensorBatch b = reader.read(i);
    EXPECT_EQ(b.lidar.points.size(), bytes / 16) << reader.bin_path(i);
    ASSERT_EQ(b.lidar.firings.size(), 1u);  // motion-compensated: one pose per sweep
    EXPECT_EQ(b.lidar.firings[0].stamp_ns, b.stamp_ns);
    total += b.lidar.points.size();
  }
  EXPECT_EQ(total, 5'817'185u);  // SOURCE.md
}

TEST(KittiSample, FirstOxtsRecordFieldByField) {
  TERRASCOPE_REQUIRE_KITTI(drive);
  std::ifstream in(drive / "oxts" / "data" / "0000000000.txt");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const OxtsRecord r = parse_oxts_line(line, "0000000000.txt:1");
  // Copied by eye from oxts/data/0000000000.txt.
  EXPECT_DOUBLE_EQ(r.lat_deg, 49.013141872681);
  EXPECT_DOUBLE_EQ(r.lon_deg, 8.4378138518088);
  EXPECT_DOUBLE_EQ(r.alt_m, 114.06644439697);
  EXPECT_DOUBLE_EQ(r.roll_rad, -0.000229);
  EXPECT_DOUBLE_EQ(r.pitch_rad, 0.009947);
  EXPECT_DOUBLE_EQ(r.yaw_rad, 1.8456953267949);
  EXPECT_DOUBLE_EQ(r.vn_mps, 11.375996992995);
  EXPECT_DOUBLE_EQ(r.ve_mps, -3.290687456108);
  EXPECT_DOUBLE_EQ(r.vf_mps, 11.842084178285);
  EXPECT_DOUBLE_EQ(r.vl_mps, -0.083632098803428);
  EXPECT_DOUBLE_EQ(r.vu_mps, 0.040323535587709);
  EXPECT_DOUBLE_EQ(r.ax_mps2, -0.43999459306673);
  EXPECT_DOUBLE_EQ(r.ay_mps2, 0.088955239453583);
  EXPECT_DOUBLE_EQ(r.az_mps2, 9.663174859472);
  EXPECT_DOUBLE_EQ(r.af_mps2, -0.35754827095883);
  EXPECT_DOUBLE_EQ(r.al_mps2, 0.090143876653998);
  EXPECT_DOUBLE_EQ(r.au_mps2, 9.6666150394393);
  EXPECT_DOUBLE_EQ(r.wx_radps, -0.0022083457830958);
  EXPECT_DOUBLE_EQ(r.wy_radps, 0.025055454998679);
  EXPECT_DOUBLE_EQ(r.wz_radps, 0.0062110895146255);
  EXPECT_DOUBLE_EQ(r.wf_radps, -0.0021447310313027);
  EXPECT_DOUBLE_EQ(r.wl_radps, 0.025057189512882);
  EXPECT_DOUBLE_EQ(r.wu_radps, 0.006226415927148);
  EXPECT_DOUBLE_EQ(r.pos_accuracy_m, 0.14961617559609);
  EXPECT_DOUBLE_EQ(r.vel_accuracy_mps, 0.031827660925679);
  EXPECT_EQ(r.navstat, 4);
  EXPECT_EQ(r.numsats, 8);
  EXPECT_EQ(r.posmode, 4);
  EXPECT_EQ(r.velmode, 4);
  EXPECT_EQ(r.orimode, 0);
}

TEST(KittiSample, CalibrationIsInvertedAndChained) {
  TERRASCOPE_REQUIRE_KITTI(drive);
  KittiRawReader reader(drive, {.load_images = false});
  const RigCalibration& rig = *reader.rig();
  // calib_imu_to_velo.txt holds T_velo_imu = [R | T]; its inverse has translation −Rᵀ·T,
  // multiplied out by hand from the file's numbers: the Velodyne sits 0.81 m ahead of, 0.31 m
  // right of and 0.80 m above the IMU.
  EXPECT_NEAR(rig.T_imu_lidar.translation().x(), 0.810544, 1e-5);
  EXPECT_NEAR(rig.T_imu_lidar.translation().y(), -0.307054, 1e-5);
  EXPECT_NEAR(rig.T_imu_lidar.translation().z(), 0.802724, 1e-5);
  // And the rotation is Rᵀ: the file's R(0, 1) = 7.553071e-04 becomes element (1, 0).
  EXPECT_NEAR(rig.T_imu_lidar.linear()(1, 0), 7.553071e-04, 1e-6);
  ASSERT_EQ(rig.cameras.size(), 1u);  // the sample has image_02 only
  const CameraCalibration& cam = rig.cameras[0];
  EXPECT_EQ(cam.name, "image_02");
  EXPECT_EQ(cam.width_px, 1242);
  EXPECT_EQ(cam.height_px, 375);
  EXPECT_DOUBLE_EQ(cam.K(0, 0), 721.5377);
  EXPECT_DOUBLE_EQ(cam.K(0, 2), 609.5593);
  // K · T_cam_lidar must equal P_rect_02 · R_rect_00 · T_cam0_velo, multiplied out here from
  // the numbers in the calibration files.
  const Eigen::Matrix<double, 3, 4> P = cam.projection_matrix();
  Eigen::Matrix4d R_rect = Eigen::Matrix4d::Identity();
  R_rect.topLeftCorner<3, 3>() << 9.999239e-01, 9.837760e-03, -7.445048e-03, -9.869795e-03, 9.999421e-01,
      -4.278459e-03, 7.402527e-03, 4.351614e-03, 9.999631e-01;
  Eigen::Matrix4d T_velo = Eigen::Matrix4d::Identity();
  T_velo << 7.533745e-03, -9.999714e-01, -6.166020e-04, -4.069766e-03, 1.480249e-02, 7.280733e-04,
      -9.998902e-01, -7.631618e-02, 9.998621e-01, 7.523790e-03, 1.480755e-02, -2.717806e-01, 0, 0, 0, 1;
  Eigen::Matrix<double, 3, 4> P_rect;
  P_rect << 7.215377e+02, 0, 6.095593e+02, 4.485728e+01, 0, 7.215377e+02, 1.728540e+02, 2.163791e-01, 0, 0, 1,
      2.745884e-03;
  const Eigen::Matrix<double, 3, 4> expected = P_rect * R_rect * T_velo;
  EXPECT_LT((P - expected).cwiseAbs().maxCoeff(), 1e-3) << P << "\n\n" << expected;
}

TEST(KittiSample, TrajectoryCoversTheDrivenDistance) {
  TERRASCOPE_REQUIRE_KITTI(drive);
  KittiRawReader reader(drive, {.load_images = false});
  ASSERT_EQ(reader.nav().size(), 50u);
  const NavSample& first = reader.nav().front();
  const LocalTangentPlane world({first.lat_deg, first.lon_deg, first.alt_m});
  const Eigen::Vector3d p0 = pose_from_nav(reader.nav()[0], world).translation();
  const Eigen::Vector3d p19 = pose_from_nav(reader.nav()[19], world).translation();
  // SOURCE.md: the first 20 frames cover about 22.7 m.
  EXPECT_NEAR((p19 - p0).norm(), 22.7, 0.3);
  // The car heads along yaw ≈ 1.85 rad (north-north-west): the motion agrees.
  const Eigen::Vector3d d = (p19 - p0).normalized();
  EXPECT_NEAR(std::atan2(d.y(), d.x()), 1.85, 0.05);
}

TEST(KittiSample, RandomAccessByTimeAndBatchContents) {
  TERRASCOPE_REQUIRE_KITTI(drive);
  KittiRawReader reader(drive);
  EXPECT_EQ(reader.index_at(reader.stamp_ns(17)), 17u);
  EXPECT_EQ(reader.index_at(reader.stamp_ns(17) + 50'000'000), 17u);
  EXPECT_EQ(reader.index_at(reader.stamp_ns(17) - 1), 16u);
  EXPECT_EQ(reader.index_at(0), 0u);
  EXPECT_EQ(reader.index_at(reader.stamp_ns(49) + 1'000'000'000), 49u);
  const SensorBatch b = reader.read(17);
  ASSERT_EQ(b.images.size(), 1u);
  EXPECT_EQ(b.images[0].bgr.cols, 1242);
  EXPECT_EQ(b.images[0].bgr.rows, 375);
  // The navigation samples bracket the sweep's time.
  ASSERT_GE(b.nav.size(), 2u);
  EXPECT_LE(b.nav.front().stamp_ns, b.stamp_ns);
  EXPECT_GE(b.nav.back().stamp_ns, b.stamp_ns);
}

}  // namespace
}  // namespace terrascope

namespace terrascope {
namespace {

// LiDAR points of the sample and the pixel of image_02 where each appears, picked by eye from
// enlarged crops of the image before any projection was computed (a pole's sign plate, a
// parked car's rear edge and licence plate, a kerb below a sign post). Eye uncertainty is
// ±1–2.5 px; the calibration chain must land within 5 px.
struct Correspondence {
  std::size_t frame;
  std::size_t point;  // record index in the frame's .bin
  Eigen::Vector3d xyz_m;
  Eigen::Vector2d eye_px;
  const char* what;
};

TEST(KittiSample, HandPickedCorrespondencesProjectWithin5Px) {
  TERRASCOPE_REQUIRE_KITTI(drive);
  const Correspondence picks[] = {
      {30, 2810, {11.140, -6.364, 0.561}, {1036.0, 133.0}, "pole: lower edge of the blue parking sign plate"},
      {49, 55785, {9.033, -2.621, -1.070}, {828.5, 260.0}, "car: right-rear body edge at the plate's row"},
      {49, 55794, {8.895, -2.103, -1.034}, {790.5, 260.0}, "car: lower-right corner of the licence plate"},
      {25, 49617, {13.325, -5.062, -1.551}, {890.0, 258.0}, "kerb: top of the right kerb below the sign post"},
  };
  KittiRawReader reader(drive, {.load_images = false});
  const CameraCalibration& cam = reader.rig()->cameras.at(0);
  for (const Correspondence& c : picks) {
    SCOPED_TRACE(c.what);
    const SensorBatch b = reader.read(c.frame);
    ASSERT_LT(c.point, b.lidar.points.size());
    const LidarPoint& p = b.lidar.points[c.point];
    // The record is the point we picked (the reader keeps the file's order).
    EXPECT_NEAR(p.x_m, c.xyz_m.x(), 1e-3);
    EXPECT_NEAR(p.y_m, c.xyz_m.y(), 1e-3);
    EXPECT_NEAR(p.z_m, c.xyz_m.z(), 1e-3);
    const auto px = cam.project(Eigen::Vector3f(p.x_m, p.y_m, p.z_m).cast<double>());
    ASSERT_TRUE(px);
    EXPECT_LT((*px - c.eye_px).norm(), 5.0) << "projected to " << px->transpose();
  }
}

}  // namespace
}  // namespace terrascope
