#include "core/export/tum_trajectory.hpp"

#include <cstdio>
#include <fstream>
#include <map>

#include "core/base/error.hpp"

namespace terrascope {

TrajectoryEntry trajectory_entry(const RegistrationStats& r, PlacedBy placed_by) {
  TrajectoryEntry e{.index = r.index, .stamp_ns = r.stamp_ns, .T_world_lidar = r.T_world_lidar, .why_not = {},
                    .placed_by = to_string(placed_by)};
  if (r.rejected) {
    e.T_world_lidar.reset();
    e.why_not = std::string(to_string(r.rejection));
  }
  return e;
}

void write_tum_trajectory(const std::filesystem::path& path, const std::optional<Geodetic>& anchor,
                          const std::vector<TrajectoryEntry>& entries) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw IoError(path.string() + ": cannot write the trajectory");
  char line[256];
  out << "# terrascope trajectory: t x y z qx qy qz qw (TUM); t: Unix seconds; x y z: the LiDAR in the map's ENU frame (m)\n";
  if (anchor) {
    std::snprintf(line, sizeof line, "# anchor: latitude %.9f deg, longitude %.9f deg, height %.3f m (WGS84)\n",
                  anchor->lat_deg, anchor->lon_deg, anchor->alt_m);
    out << line;
  } else {
    out << "# anchor: none (no sweep was placed)\n";
  }
  std::size_t mapped = 0;
  for (const TrajectoryEntry& e : entries) mapped += e.T_world_lidar ? 1U : 0U;
  std::snprintf(line, sizeof line, "# sweeps: %zu, mapped %zu, not mapped %zu\n", entries.size(), mapped,
                entries.size() - mapped);
  out << line;
  std::map<std::string, std::size_t> placed;
  for (const TrajectoryEntry& e : entries) {
    if (e.T_world_lidar && !e.placed_by.empty()) ++placed[e.placed_by];
  }
  if (!placed.empty()) {
    out << "# placed by:";
    for (const auto& [by, n] : placed) out << " " << by << " " << n;
    out << "\n";
  }
  for (const TrajectoryEntry& e : entries) {
    if (e.T_world_lidar) continue;
    std::snprintf(line, sizeof line, "# not mapped: sweep %zu at %lld.%09lld: %s\n", e.index,
                  static_cast<long long>(e.stamp_ns / 1'000'000'000), static_cast<long long>(e.stamp_ns % 1'000'000'000),
                  e.why_not.empty() ? "no pose" : e.why_not.c_str());
    out << line;
  }
  for (const TrajectoryEntry& e : entries) {
    if (!e.T_world_lidar) continue;
    Eigen::Quaterniond q(e.T_world_lidar->linear());
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d t = e.T_world_lidar->translation();
    std::snprintf(line, sizeof line, "%lld.%09lld %.4f %.4f %.4f %.9f %.9f %.9f %.9f\n",
                  static_cast<long long>(e.stamp_ns / 1'000'000'000), static_cast<long long>(e.stamp_ns % 1'000'000'000),
                  t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    out << line;
  }
  out.flush();
  if (!out) throw IoError(path.string() + ": cannot write the trajectory (disk full?)");
}

}  // namespace terrascope
