#pragma once
// A navigation solution from GPS + IMU, in geodetic coordinates and OXTS attitude.

#include <cstdint>

namespace terrascope {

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
};

}  // namespace terrascope
