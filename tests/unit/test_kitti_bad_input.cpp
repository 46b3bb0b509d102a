// Bad KITTI input: each case gives a typed error or a counted warning naming file and
// line/offset, and keeps what it can.

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "core/base/error.hpp"
#include "core/logs/kitti_raw_reader.hpp"
#include "kitti_fixture.hpp"
#include "tests/support/memory_cap.hpp"

namespace terrascope {
namespace {

using test::KittiFixture;

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

std::string all_messages(const Diagnostics& d) {
  std::string s;
  for (const auto& m : d.messages()) s += m + "\n";
  return s;
}

TEST(KittiBadInput, ValidFixtureReadsCleanly) {
  KittiFixture fx(3);
  KittiRawReader reader(fx.drive());
  EXPECT_EQ(reader.size(), 3u);
  EXPECT_EQ(reader.nav().size(), 3u);
  EXPECT_EQ(reader.diagnostics().total(), 0u) << all_messages(reader.diagnostics());
  EXPECT_EQ(reader.read(1).lidar.points.size(), 3u);
}

TEST(KittiBadInput, BinSizeNotAMultipleOf16KeepsTheWholeRecords) {
  KittiFixture fx(2);
  const auto bin = fx.drive() / "velodyne_points" / "data" / KittiFixture::name(1, ".bin");
  std::filesystem::resize_file(bin, 3 * 16 + 7);  // three records and 7 stray bytes
  KittiRawReader reader(fx.drive());
  const SensorBatch b = reader.read(1);
  EXPECT_EQ(b.lidar.points.size(), 3u);
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kBadRecord), 1u);
  const std::string msg = all_messages(reader.diagnostics());
  EXPECT_TRUE(contains(msg, bin.filename().string())) << msg;
  EXPECT_TRUE(contains(msg, "offset 48")) << msg;
}

TEST(KittiBadInput, NonFinitePointsAreDroppedAndCounted) {
  KittiFixture fx(1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  fx.write_points(0, {{1, 1, 1, 0}, {nan, 0, 0, 0}, {2, 2, 2, 0}, {0, -inf, 0, 0}, {3, 3, 3, 0}});
  KittiRawReader reader(fx.drive());
  const SensorBatch b = reader.read(0);
  ASSERT_EQ(b.lidar.points.size(), 3u);
  EXPECT_FLOAT_EQ(b.lidar.points[2].x_m, 3.0F);  // order of the good points kept
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kNonFinitePoint), 1u);
  const std::string msg = all_messages(reader.diagnostics());
  EXPECT_TRUE(contains(msg, "2 non-finite")) << msg;
  EXPECT_TRUE(contains(msg, "offset 16")) << msg;  // the second record
}

TEST(KittiBadInput, MalformedAndShortOxtsLinesAreSkippedWithTheirFile) {
  KittiFixture fx(4);
  KittiFixture::write(fx.drive() / "oxts" / "data" / KittiFixture::name(1, ".txt"), "49.0 8.4 oops\n");
  KittiFixture::write(fx.drive() / "oxts" / "data" / KittiFixture::name(2, ".txt"), "49.0 8.4 114.0 0 0\n");
  KittiFixture::write(fx.drive() / "oxts" / "data" / KittiFixture::name(3, ".txt"), "");
  KittiRawReader reader(fx.drive());
  EXPECT_EQ(reader.nav().size(), 1u);
  EXPECT_EQ(reader.size(), 4u);  // the sweeps themselves are fine
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kBadRecord), 3u);
  const std::string msg = all_messages(reader.diagnostics());
  EXPECT_TRUE(contains(msg, KittiFixture::name(1, ".txt:1"))) << msg;
  EXPECT_TRUE(contains(msg, KittiFixture::name(2, ".txt:1: OXTS record has 5 fields"))) << msg;
  EXPECT_TRUE(contains(msg, KittiFixture::name(3, ".txt:1: empty"))) << msg;
}

TEST(KittiBadInput, MissingCalibrationFileIsACalibrationErrorNamingIt) {
  KittiFixture fx(1);
  std::filesystem::remove(fx.root() / "2011_09_26" / "calib_imu_to_velo.txt");
  try {
    KittiRawReader reader(fx.drive());
    FAIL() << "expected CalibrationError";
  } catch (const CalibrationError& e) {
    EXPECT_TRUE(contains(e.what(), "calib_imu_to_velo.txt")) << e.what();
  }
}

TEST(KittiBadInput, CalibrationWithAMissingKeyOrABadRotationIsACalibrationError) {
  KittiFixture fx(1);
  const auto cam = fx.root() / "2011_09_26" / "calib_cam_to_cam.txt";
  KittiFixture::write(cam, "R_rect_00: 1 0 0 0 1 0 0 0 1\nS_rect_02: 1242 375\n");
  try {
    KittiRawReader reader(fx.drive());
    FAIL() << "expected CalibrationError";
  } catch (const CalibrationError& e) {
    EXPECT_TRUE(contains(e.what(), "calib_cam_to_cam.txt: camera 02 has neither 'P_rect_02'")) << e.what();
  }
  KittiFixture::write(fx.root() / "2011_09_26" / "calib_velo_to_cam.txt", "R: 2 0 0 0 1 0 0 0 1\nT: 0 0 0\n");
  EXPECT_THROW(KittiRawReader{fx.drive()}, CalibrationError);
}

TEST(KittiBadInput, NonMonotonicSweepTimesDropTheSweepWithAWarning) {
  KittiFixture fx(4);
  KittiFixture::write(fx.drive() / "velodyne_points" / "timestamps.txt",
                      "2011-09-26 13:10:50.1\n2011-09-26 13:10:51.1\n2011-09-26 13:10:50.5\n"
                      "2011-09-26 13:10:52.1\n");
  KittiRawReader reader(fx.drive());
  EXPECT_EQ(reader.size(), 3u);
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kNonMonotonicTime), 1u);
  const std::string msg = all_messages(reader.diagnostics());
  EXPECT_TRUE(contains(msg, "timestamps.txt:3")) << msg;
  EXPECT_TRUE(contains(msg, KittiFixture::name(2, ".bin"))) << msg;
  for (std::size_t i = 1; i < reader.size(); ++i) EXPECT_GT(reader.stamp_ns(i), reader.stamp_ns(i - 1));
}

TEST(KittiBadInput, UnparsableTimestampLineIsCountedWithItsLine) {
  KittiFixture fx(3);
  KittiFixture::write(fx.drive() / "velodyne_points" / "timestamps.txt",
                      "2011-09-26 13:10:50.1\ngarbage\n2011-09-26 13:10:52.1\n");
  KittiRawReader reader(fx.drive());
  EXPECT_EQ(reader.size(), 2u);
  EXPECT_TRUE(contains(all_messages(reader.diagnostics()), "timestamps.txt:2: not a timestamp"));
}

TEST(KittiBadInput, EmptyOrMissingDirectoriesAreIoErrors) {
  const auto empty = std::filesystem::temp_directory_path() / ("terrascope_empty_" + std::to_string(::getpid()));
  std::filesystem::create_directories(empty);
  try {
    KittiRawReader reader(empty);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_TRUE(contains(e.what(), empty.string())) << e.what();
  }
  EXPECT_THROW(KittiRawReader{empty / "does_not_exist"}, IoError);
  std::filesystem::create_directories(empty / "velodyne_points" / "data");
  EXPECT_THROW(KittiRawReader{empty}, ParseError);  // the folder is there but holds no sweep
  std::filesystem::remove_all(empty);
}

TEST(KittiBadInput, MissingImageIsACountedWarning) {
  KittiFixture fx(1);  // the fixture writes no PNGs
  KittiRawReader reader(fx.drive());
  const SensorBatch b = reader.read(0);
  EXPECT_TRUE(b.images.empty());
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kMissingFile), 1u);
  KittiRawReader no_images(fx.drive(), KittiReaderOptions{.load_images = false});
  EXPECT_EQ(no_images.read(0).images.size(), 1u);  // the stamp without pixels
  EXPECT_EQ(no_images.diagnostics().count(WarningKind::kMissingFile), 0u);
}

// An image is decoded only when its header says the calibrated size (1242 × 375 here): one of
// another size is skipped with a warning naming it, and a PNG whose header claims 60000 × 60000
// is refused from the header, in a child capped at 512 MB more address space (OpenCV would
// allocate 10 GB for it).
TEST(KittiBadInput, AnImageOfAnotherSizeThanItsCalibrationIsSkippedByName) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves more address space than the cap allows";
#endif
  KittiFixture fx(3);
  const std::filesystem::path data = fx.drive() / "image_02" / "data";
  cv::imwrite((data / "0000000000.png").string(), cv::Mat(375, 1242, CV_8UC3, cv::Scalar(10, 20, 30)));
  cv::imwrite((data / "0000000001.png").string(), cv::Mat(376, 1241, CV_8UC3, cv::Scalar(10, 20, 30)));
  cv::imwrite((data / "0000000002.png").string(), cv::Mat(375, 1242, CV_8UC3, cv::Scalar(10, 20, 30)));
  {  // the third's IHDR says 60000 × 60000 (its CRC no longer matches: the header is read first)
    std::fstream f(data / "0000000002.png", std::ios::binary | std::ios::in | std::ios::out);
    const char big[8] = {0, 0, '\xEA', '\x60', 0, 0, '\xEA', '\x60'};
    f.seekp(16);
    f.write(big, sizeof big);
  }
  const int rc = with_memory_cap([&] {
    KittiRawReader reader(fx.drive());
    if (reader.read(0).images.size() != 1 || reader.read(0).images[0].bgr.cols != 1242) return 1;
    if (!reader.read(1).images.empty() || !reader.read(2).images.empty()) return 2;
    if (reader.diagnostics().count(WarningKind::kUnusableImage) != 2) return 3;
    const std::string m = all_messages(reader.diagnostics());
    if (!contains(m, "0000000001.png: not an image of camera image_02 (1242 × 375 px): it is 1241 × 376 px")) return 4;
    return contains(m, "0000000002.png: not an image of camera image_02 (1242 × 375 px): it is 60000 × 60000 px") ? 0 : 5;
  });
  EXPECT_EQ(rc, 0);
}

}  // namespace
}  // namespace terrascope
