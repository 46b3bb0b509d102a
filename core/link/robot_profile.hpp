#pragma once
// A robot profile: what the operator station needs to know of a robot to map from its link —
// its sensors (LiDAR model, cameras with intrinsics and extrinsics), the navigation lever arm,
// and where its streams are (addresses, ports, the link key's file). A TOML file
// (docs/robot-link.md shows one); the simulator writes its own and sends it on its stream.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "core/geometry/calibration.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {

struct LinkPorts {
  std::uint16_t lidar = 2368;     // Velodyne data packets, UDP, robot → operator
  std::uint16_t position = 8308;  // Velodyne position packets ($GPRMC), UDP, robot → operator
  std::uint16_t nav = 8310;       // navigation datagrams, UDP, robot → operator
  std::uint16_t stream = 8311;    // profile and camera frames, TCP, the robot listens
  std::uint16_t command = 8312;   // drive commands, UDP, operator → robot
};

struct RobotProfile {
  std::string name = "robot";
  std::string host = "127.0.0.1";  // the robot's address (stream and commands go there)
  LinkPorts ports;
  // The pre-shared link key (raw bytes, mode 0600); relative to the profile. An operator's own
  // profile names it; the profile a robot sends never does.
  std::filesystem::path key_file;
  VelodyneModel lidar_model = VelodyneModel::kHdl32e;
  // A bare sensor's address: its packets cannot be signed, so they are taken unsigned — from this
  // address only, and marked unauthenticated. Empty: the robot relays them, signed.
  std::string sensor_host;
  // The navigation solution's reference point (e.g. a GPS antenna) in the IMU frame. The rig's
  // T_imu_lidar below is relative to the IMU; rig() folds the lever arm in.
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();
  RigCalibration rig_imu;  // T_imu_lidar and the cameras, as calibrated

  // The rig the pipeline uses: the LiDAR relative to the navigation solution's frame (a
  // solution at the antenna puts the IMU at −lever arm from it, with the same attitude).
  RigCalibration rig() const;
};

// Throws ConfigError naming the file (or `origin`), the line and the key when the text is not
// a valid profile: TOML syntax, a missing or mistyped key, a port out of range, a rotation
// that is not one, a camera without a positive focal length or size.
RobotProfile parse_robot_profile(std::string_view toml, const std::string& origin);
RobotProfile read_robot_profile(const std::filesystem::path& path);  // + IoError
std::string format_robot_profile(const RobotProfile& profile);          // parses back to the same
void write_robot_profile(const RobotProfile& profile, const std::filesystem::path& path);  // IoError

}  // namespace terrascope
