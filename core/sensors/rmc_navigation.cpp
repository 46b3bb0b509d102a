#include "core/sensors/rmc_navigation.hpp"

#include <cmath>
#include <numbers>

#include "core/sensors/velodyne_decoder.hpp"

namespace terrascope {

std::optional<NavSample> RmcNavigation::add(const PositionPacket& p, std::int64_t reference_ns) {
  if (!p.fix || !p.fix->valid || !std::isfinite(p.fix->lat_deg) || !std::isfinite(p.fix->lon_deg)) return std::nullopt;
  const RmcFix& fix = *p.fix;
  const bool moving = std::isfinite(fix.speed_mps) && std::isfinite(fix.course_deg);
  if (moving && fix.speed_mps >= min_course_speed_mps_) {
    yaw_rad_ = (90.0 - fix.course_deg) * std::numbers::pi / 180.0;  // OXTS yaw: 0 = east, counter-clockwise
  }
  NavSample n;
  n.stamp_ns = velodyne_packet_time_ns(p.timestamp_us, reference_ns);
  n.lat_deg = fix.lat_deg;
  n.lon_deg = fix.lon_deg;
  n.yaw_rad = yaw_rad_;
  if (moving) {
    const double course = fix.course_deg * std::numbers::pi / 180.0;
    n.vel_north_mps = fix.speed_mps * std::cos(course);
    n.vel_east_mps = fix.speed_mps * std::sin(course);
  }
  n.position_mode = 1;  // a GPS fix (RMC says no more)
  n.content = nav_content::kHorizontal;
  if (moving && fix.speed_mps >= min_course_speed_mps_) n.content |= nav_content::kCourse;
  if (moving) n.content |= nav_content::kVelocity;
  return n;
}

}  // namespace terrascope
