#pragma once
// Navigation from a Velodyne's position packets: each valid $GPRMC fix becomes a NavSample —
// latitude, longitude and the course over ground as the heading, held while the sensor moves
// slower than `min_course_speed_mps` (a standing sensor's course means nothing). A fix has no
// altitude and no attitude. Used for captures and for a live sensor without a navigation stream.

#include <cstdint>
#include <optional>

#include "core/geometry/nav_sample.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {

class RmcNavigation {
 public:
  explicit RmcNavigation(double min_course_speed_mps = 0.5) : min_course_speed_mps_(min_course_speed_mps) {}

  // The sample of the packet's fix, stamped at the packet's time placed by `reference_ns` (a
  // capture or receive time); nothing when it carries no valid fix.
  std::optional<NavSample> add(const PositionPacket& packet, std::int64_t reference_ns);

 private:
  double min_course_speed_mps_;
  double yaw_rad_ = 0.0;
};

}  // namespace terrascope
