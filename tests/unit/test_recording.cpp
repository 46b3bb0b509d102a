// A simulated drive written as a KITTI-raw-like log reads back through the KITTI reader with
// its calibration, per-firing times, labels, images at their own rate and 100 Hz navigation.

#include <climits>
#include <filesystem>
#include <fstream>
#include <memory>

#include <gtest/gtest.h>

#include "core/logs/kitti_raw_reader.hpp"
#include "core/logs/kitti_raw_writer.hpp"
#include "sim/sim_source.hpp"

namespace terrascope {
namespace {

TEST(Recording, ANonEmptyFolderIsRefusedAndLeftAlone) {
  const auto dir = std::filesystem::temp_directory_path() / ("terrascope_rec_busy_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "earlier.txt") << "an earlier run"; }
  RigCalibration rig;
  rig.cameras.resize(1);
  EXPECT_THROW(KittiRawWriter(dir, rig), IoError);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1);
  std::filesystem::remove_all(dir);
  // An existing empty folder is fine.
  std::filesystem::create_directories(dir);
  EXPECT_NO_THROW(KittiRawWriter(dir, rig));
  std::filesystem::remove_all(dir);
}

TEST(Recording, SimulatedDriveRoundTripsThroughTheKittiReader) {
  const auto dir = std::filesystem::temp_directory_path() / ("terrascope_rec_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  sim::SimConfig config;
  config.duration_s = 1.0;
  config.camera_rate_hz = 5.0;
  sim::SimSource sim(config);
  std::vector<SensorBatch> written;
  std::vector<std::vector<std::uint32_t>> labels;
  std::size_t expected_images = 0;
  {
    KittiRawWriter writer(dir, *sim.rig());
    std::int64_t last_nav = INT64_MIN;
    for (std::size_t i = 0; i < sim.size(); ++i) {
      SensorBatch b = sim.read(i);
      labels.emplace_back(sim.truth().labels.begin(), sim.truth().labels.end());
      writer.write_sweep(b.lidar, labels.back());
      for (const CameraImage& im : b.images) writer.write_image(im);
      for (const NavSample& n : b.nav) {
        if (n.stamp_ns > last_nav) writer.write_nav(n);
        last_nav = std::max(last_nav, n.stamp_ns);
      }
      written.push_back(std::move(b));
    }
    // 5 Hz from t = 0 until the firing after the last one (46.08 µs on): three cameras at
    // 0, 0.2, …, 1.0 s.
    const std::int64_t end = written.back().lidar.firings.back().stamp_ns + 46'080 - config.start_stamp_ns;
    expected_images = 3 * static_cast<std::size_t>((end - 1) / 200'000'000 + 1);
    EXPECT_EQ(expected_images, 18u);
    EXPECT_EQ(writer.images(), expected_images);
  }

  KittiRawReader reader(dir);
  ASSERT_EQ(reader.size(), written.size());
  EXPECT_EQ(reader.diagnostics().total(), 0u);
  // 100 Hz navigation over the drive, unsynced with the sweeps.
  EXPECT_NEAR(static_cast<double>(reader.nav().size()), 100.0, 3.0);
  // The per-camera calibration survives exactly (to the printed precision).
  const RigCalibration& rig = *reader.rig();
  ASSERT_EQ(rig.cameras.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_LT((rig.cameras[c].K - sim.rig()->cameras[c].K).norm(), 1e-9);
    EXPECT_LT((rig.cameras[c].T_cam_lidar.matrix() - sim.rig()->cameras[c].T_cam_lidar.matrix()).norm(), 1e-9);
    EXPECT_EQ(rig.cameras[c].width_px, 659);
  }
  EXPECT_LT((rig.T_imu_lidar.matrix() - sim.rig()->T_imu_lidar.matrix()).norm(), 1e-9);

  std::size_t images = 0;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const SensorBatch b = reader.read(i);
    const SensorBatch& w = written[i];
    ASSERT_EQ(b.lidar.points.size(), w.lidar.points.size());
    EXPECT_EQ(b.lidar.points.back().x_m, w.lidar.points.back().x_m);
    // Every firing keeps its own time (to the ns).
    ASSERT_EQ(b.lidar.firings.size(), w.lidar.firings.size());
    EXPECT_EQ(b.lidar.firings[100].stamp_ns, w.lidar.firings[100].stamp_ns);
    EXPECT_EQ(b.lidar.firings[100].begin, w.lidar.firings[100].begin);
    EXPECT_EQ(reader.labels(i), labels[i]);
    images += b.images.size();
    // An image belongs to the sweep that was turning when it was taken: from its first firing
    // to the next sweep's first firing.
    const std::int64_t next = i + 1 < written.size() ? written[i + 1].lidar.firings.front().stamp_ns : INT64_MAX;
    for (const CameraImage& im : b.images) {
      EXPECT_GE(im.stamp_ns, b.lidar.firings.front().stamp_ns);
      EXPECT_LT(im.stamp_ns, next);
      EXPECT_EQ(im.bgr.cols, 659);
    }
  }
  EXPECT_EQ(images, expected_images);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace terrascope
