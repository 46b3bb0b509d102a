#pragma once
// KITTI raw calibration: calib_cam_to_cam.txt, calib_velo_to_cam.txt and
// calib_imu_to_velo.txt of one recording date.

#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry/calibration.hpp"

namespace terrascope {

// "key: v1 v2 ..." lines; keys whose values are not all numbers (calib_time) are kept empty.
// Throws CalibrationError when the file is missing or unreadable.
struct KittiCalibFile {
  std::filesystem::path path;
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, int> line_of;

  static KittiCalibFile read(const std::filesystem::path& path);
  // The same from text already in memory; `path` only names it in messages.
  static KittiCalibFile parse(std::string_view text, const std::filesystem::path& path);
  // The values of `key`, which must have exactly `count` numbers (CalibrationError otherwise).
  const std::vector<double>& get(const std::string& key, std::size_t count) const;
};

// The rig of a KITTI recording: T_imu_lidar (calib_imu_to_velo.txt is T_velo_imu, inverted
// here) and the cameras `camera_ids` (0–3), each with K = P_rect_0x[:, :3] and
// T_cam_lidar = [I | K⁻¹·P_rect_0x[:, 3]] · R_rect_00 · T_cam0_velo, so that
// K · T_cam_lidar = P_rect_0x · R_rect_00 · T_cam0_velo.
//
// Our recordings use the same files in a per-camera form (three cameras facing different ways
// share no rectification): calib_cam_to_cam.txt holds S_0x, K_0x and D_0x (zero: rectified
// images), calib_velo_to_cam.txt holds each camera's R_0x and T_0x from the LiDAR.
RigCalibration read_kitti_calibration(const std::filesystem::path& date_dir, std::span<const int> camera_ids);

// Writes `rig` in the per-camera form, cameras numbered 00, 01, … in rig order.
void write_kitti_calibration(const std::filesystem::path& dir, const RigCalibration& rig);

}  // namespace terrascope
