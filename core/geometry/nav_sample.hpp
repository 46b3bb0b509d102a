#pragma once
// A navigation solution from GPS + IMU, in geodetic coordinates and OXTS attitude.

#include <cstdint>

namespace terrascope {

// What a navigation sample measures. An INS (KITTI's OXTS, the simulator's GPS/IMU, the robot
// link's navigation datagram) gives all of it; a GPS receiver's fix only some: a Velodyne's
// $GPRMC has the horizontal position and, while moving, the course — no altitude, no attitude.
// The fields a sample does not measure hold 0 (the yaw of a course-only fix holds the course).
namespace nav_content {
inline constexpr std::uint8_t kHorizontal = 1U << 0;  // latitude and longitude
inline constexpr std::uint8_t kAltitude = 1U << 1;
inline constexpr std::uint8_t kTilt = 1U << 2;        // roll and pitch
inline constexpr std::uint8_t kHeading = 1U << 3;     // yaw from an attitude sensor
inline constexpr std::uint8_t kCourse = 1U << 4;      // yaw from the direction of travel
inline constexpr std::uint8_t kVelocity = 1U << 5;    // vel_north/east(/up)
inline constexpr std::uint8_t kIns = kHorizontal | kAltitude | kTilt | kHeading | kVelocity;
}  // namespace nav_content

struct NavSample {
  std::int64_t stamp_ns = 0;
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;
  // OXTS convention: roll positive = left side up, pitch positive = front down,
  // yaw 0 = east, positive counter-clockwise (KITTI dataformat.txt).
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
  double vel_north_mps = 0.0;
  double vel_east_mps = 0.0;
  double vel_up_mps = 0.0;
  double pos_accuracy_m = 0.0;
  int num_satellites = 0;
  int position_mode = 0;  // OXTS posmode: 0 none, ... 5 RTK integer
  std::uint8_t content = nav_content::kIns;  // what of the above was measured (nav_content)
};

// A sample with the whole pose (position with altitude, roll, pitch and heading): what the
// trajectory can take as it stands.
inline bool has_full_pose(const NavSample& n) {
  constexpr std::uint8_t kPose = nav_content::kHorizontal | nav_content::kAltitude | nav_content::kTilt | nav_content::kHeading;
  return (n.content & kPose) == kPose;
}

}  // namespace terrascope
