#include "core/build_summary.hpp"

#include <cstdio>

#include <nlohmann/json.hpp>

namespace terrascope {

void BuildSummary::add(const BatchReport& r) {
  if (frames == 0) first_stamp_ns = r.stamp_ns;
  ++frames;
  points_sensed += r.points_sensed;
  voxels_registered += r.counters.new_voxels;
  redundant_points += r.counters.redundant;
  points_outside_window += r.counters.points_outside;
  points_without_pose += r.points_without_pose;
  ground_voxels += r.terrain.ground;
  nonground_voxels += r.terrain.nonground;
  colored_voxels += r.terrain.colored;
  images_used += r.terrain.images_used;
  images_skipped += r.terrain.images_skipped;
  batches_rejected += r.rejected ? 1 : 0;
  batches_empty += r.points_sensed == 0 ? 1 : 0;
  log_duration_s = static_cast<double>(r.stamp_ns - first_stamp_ns) * 1e-9;
  times.read_ms.push_back(r.read_ms);
  times.registration_ms.push_back(r.registration_ms);
  if (r.counters.new_voxels > 0) {
    times.segmentation_ms.push_back(r.terrain.segmentation_ms);
    times.color_ms.push_back(r.terrain.color_ms);
    times.pdb_ms.push_back(r.terrain.pdb_ms);
    times.mdb_ms.push_back(r.terrain.mdb_ms);
  }
  if (r.terrain.color_mesh_ms > 0.0) times.color_mesh_ms.push_back(r.terrain.color_mesh_ms);
}

std::string BuildSummary::to_json() const {
  nlohmann::json j;
  j["source"] = source;
  j["frames"] = frames;
  j["points_sensed"] = points_sensed;
  j["voxels_registered"] = voxels_registered;
  j["redundant_points"] = redundant_points;
  j["points_outside_window"] = points_outside_window;
  j["points_without_pose"] = points_without_pose;
  j["ground_voxels"] = ground_voxels;
  j["nonground_voxels"] = nonground_voxels;
  j["colored_voxels"] = colored_voxels;
  j["images_used"] = images_used;
  j["images_skipped"] = images_skipped;
  j["batches_rejected"] = batches_rejected;
  j["batches_dropped"] = batches_dropped;
  j["batches_empty"] = batches_empty;
  j["nodes"] = nodes;
  j["ground_cells"] = ground_cells;
  j["warnings"] = warnings;
  j["log_duration_s"] = log_duration_s;
  j["wall_s"] = wall_s;
  j["real_time_factor"] = real_time_factor();
  j["median_ms"] = {{"read", median(times.read_ms)},
                    {"registration", median(times.registration_ms)},
                    {"segmentation", median(times.segmentation_ms)},
                    {"color", median(times.color_ms)},
                    {"pdb", median(times.pdb_ms)},
                    {"mdb", median(times.mdb_ms)},
                    {"color_mesh", median(times.color_mesh_ms)}};
  return j.dump(2);
}

std::string BuildSummary::to_text() const {
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "%s: %zu frames over %.2f s, %llu points sensed, %llu voxels registered\n"
      "  ground %llu, nonground %llu (colored %llu of all voxels), %zu nodes, %zu ground cells\n"
      "  rejected %zu batches (pose sanity), dropped %zu, empty %zu; images used %llu, skipped %llu; %zu warnings\n"
      "  median ms per batch: read %.2f, registration %.2f, segmentation %.3f, color %.3f, pdb %.3f, mdb %.3f, "
      "color mesh %.2f\n"
      "  wall %.2f s: %.2fx real time\n",
      source.c_str(), frames, log_duration_s, static_cast<unsigned long long>(points_sensed),
      static_cast<unsigned long long>(voxels_registered), static_cast<unsigned long long>(ground_voxels),
      static_cast<unsigned long long>(nonground_voxels), static_cast<unsigned long long>(colored_voxels), nodes,
      ground_cells, batches_rejected, batches_dropped, batches_empty, static_cast<unsigned long long>(images_used),
      static_cast<unsigned long long>(images_skipped), warnings, median(times.read_ms), median(times.registration_ms),
      median(times.segmentation_ms), median(times.color_ms), median(times.pdb_ms), median(times.mdb_ms),
      median(times.color_mesh_ms), wall_s, real_time_factor());
  return buf;
}

std::string format_build_line(const BatchReport& r, std::int64_t first_stamp_ns) {
  char buf[320];
  if (r.rejected) {
    std::snprintf(buf, sizeof buf, "batch %5zu  t %7.2f s  REJECTED (pose sanity): %zu points not registered", r.index,
                  static_cast<double>(r.stamp_ns - first_stamp_ns) * 1e-9, r.points_rejected);
    return buf;
  }
  std::snprintf(
      buf, sizeof buf,
      "batch %5zu  t %7.2f s  points %7zu  new %6llu  ground %6zu  nonground %6zu  colored %6zu  painted %6zu  "
      "read %6.2f  reg %5.2f  seg %5.3f  color %5.3f  pdb %5.3f  mdb %5.3f  cmesh %5.2f ms",
      r.index, static_cast<double>(r.stamp_ns - first_stamp_ns) * 1e-9, r.points_sensed,
      static_cast<unsigned long long>(r.counters.new_voxels), r.terrain.ground, r.terrain.nonground, r.terrain.colored,
      r.terrain.vertices_painted, r.read_ms, r.registration_ms, r.terrain.segmentation_ms, r.terrain.color_ms,
      r.terrain.pdb_ms, r.terrain.mdb_ms, r.terrain.color_mesh_ms);
  return buf;
}

}  // namespace terrascope
