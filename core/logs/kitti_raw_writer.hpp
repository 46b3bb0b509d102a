#pragma once
// Writes a drive as a KITTI-raw-like directory that KittiRawReader reads back:
//   calib_imu_to_velo.txt, calib_velo_to_cam.txt, calib_cam_to_cam.txt   (per-camera form)
//   velodyne_points/data/NNNNNNNNNN.bin    float32 x, y, z, reflectance per point (sensor frame)
//   velodyne_points/data/NNNNNNNNNN.time   int32 ns of each point after the sweep's time
//   velodyne_points/data/NNNNNNNNNN.label  uint32 SemanticKITTI label per point (when known)
//   velodyne_points/timestamps{,_start,_end}.txt
//   image_0C/data/NNNNNNNNNN.png + image_0C/timestamps.txt, at the cameras' own rate
//   oxts/data/NNNNNNNNNN.txt + oxts/timestamps.txt, at the navigation rate (as KITTI's unsynced data)
// Timestamps files are appended as records are written, so an interrupted recording keeps
// everything written so far.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <vector>

#include "core/sensors/sensor_batch.hpp"

namespace terrascope {

class KittiRawWriter {
 public:
  // Creates the folders and writes the calibration; throws IoError when it cannot.
  KittiRawWriter(const std::filesystem::path& dir, const RigCalibration& rig);

  void write_sweep(const LidarSweep& sweep, std::span<const std::uint32_t> labels = {});
  void write_image(const CameraImage& image);
  void write_nav(const NavSample& nav);

  std::size_t sweeps() const { return sweeps_; }
  std::size_t images() const { return images_; }
  std::size_t nav_records() const { return nav_; }

 private:
  std::ofstream& stream(std::ofstream& s, const std::filesystem::path& path);
  void check(const std::ofstream& s, const std::filesystem::path& path) const;

  std::filesystem::path dir_;
  std::size_t sweeps_ = 0;
  std::size_t images_ = 0;
  std::size_t nav_ = 0;
  std::vector<std::size_t> images_per_camera_;
  std::ofstream velo_stamps_, velo_start_, velo_end_, oxts_stamps_;
  std::vector<std::ofstream> image_stamps_;
};

// The 30-field OXTS text record of a navigation sample (fields it does not know are 0).
std::string format_oxts_line(const NavSample& nav);

}  // namespace terrascope
