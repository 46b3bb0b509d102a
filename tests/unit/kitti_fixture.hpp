#pragma once
// Writes a small, valid KITTI raw drive (calibration, sweeps, OXTS, timestamps) into a
// temporary folder, so that tests can corrupt one piece at a time.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/sensors/sensor_batch.hpp"

namespace terrascope::test {

class KittiFixture {
 public:
  explicit KittiFixture(int frames = 3) {
    root_ = std::filesystem::temp_directory_path() /
            ("terrascope_kitti_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    std::filesystem::remove_all(root_);
    drive_ = root_ / "2011_09_26" / "2011_09_26_drive_0001_sync";
    for (const char* sub : {"velodyne_points/data", "oxts/data", "image_02/data"}) {
      std::filesystem::create_directories(drive_ / sub);
    }
    write(root_ / "2011_09_26" / "calib_imu_to_velo.txt",
          "calib_time: 25-May-2012 16:47:16\nR: 1 0 0 0 1 0 0 0 1\nT: -0.8 0.3 -0.8\n");
    write(root_ / "2011_09_26" / "calib_velo_to_cam.txt",
          "calib_time: 15-Mar-2012 11:37:16\nR: 0 -1 0 0 0 -1 1 0 0\nT: 0 -0.08 -0.27\n");
    write(root_ / "2011_09_26" / "calib_cam_to_cam.txt",
          "calib_time: 09-Jan-2012 13:57:47\nR_rect_00: 1 0 0 0 1 0 0 0 1\n"
          "S_rect_02: 1242 375\nP_rect_02: 721.5 0 609.6 44.86 0 721.5 172.9 0.216 0 0 1 0.00275\n");
    std::string velo_stamps;
    std::string oxts_stamps;
    for (int i = 0; i < frames; ++i) {
      velo_stamps += "2011-09-26 13:10:5" + std::to_string(i) + ".100000000\n";
      oxts_stamps += "2011-09-26 13:10:5" + std::to_string(i) + ".110000000\n";
      write_points(i, {{1.0F, 2.0F, 0.5F, 0.1F}, {5.0F, -1.0F, -1.5F, 0.4F}, {10.0F, 0.0F, 1.0F, 0.9F}});
      write(drive_ / "oxts" / "data" / name(i, ".txt"), oxts_line(49.0 + i * 1e-5));
    }
    write(drive_ / "velodyne_points" / "timestamps.txt", velo_stamps);
    write(drive_ / "oxts" / "timestamps.txt", oxts_stamps);
    write(drive_ / "image_02" / "timestamps.txt", velo_stamps);
  }
  ~KittiFixture() { std::filesystem::remove_all(root_); }

  const std::filesystem::path& drive() const { return drive_; }
  const std::filesystem::path& root() const { return root_; }

  static std::string name(int i, const char* ext) {
    std::string s = std::to_string(i);
    return std::string(10 - s.size(), '0') + s + ext;
  }
  static std::string oxts_line(double lat) {
    std::string line = std::to_string(lat) + " 8.4 114.0 0.01 0.02 1.5";
    for (int k = 6; k < 25; ++k) line += " 0.5";
    return line + " 4 8 4 4 0\n";
  }
  void write_points(int i, const std::vector<LidarPoint>& pts) {
    std::ofstream out(drive_ / "velodyne_points" / "data" / name(i, ".bin"), std::ios::binary);
    out.write(reinterpret_cast<const char*>(pts.data()), static_cast<std::streamsize>(pts.size() * sizeof(LidarPoint)));
  }
  static void write(const std::filesystem::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << text;
  }

 private:
  static int& counter() {
    static int c = 0;
    return c;
  }
  std::filesystem::path root_;
  std::filesystem::path drive_;
};

}  // namespace terrascope::test
