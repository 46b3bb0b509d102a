#include "core/pipeline/build_summary.hpp"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace terrascope {

void BuildSummary::add(const BatchReport& r) {
  if (frames == 0) first_stamp_ns = r.stamp_ns;
  ++frames;
  points_sensed += r.registration.points_sensed;
  voxels_registered += r.registration.counters.new_voxels;
  redundant_points += r.registration.counters.redundant;
  points_outside_window += r.registration.counters.points_outside;
  points_without_pose += r.registration.points_without_pose;
  ground_voxels += r.terrain.ground;
  nonground_voxels += r.terrain.nonground;
  colored_voxels += r.terrain.colored;
  images_used += r.terrain.images_used;
  images_skipped += r.terrain.images_skipped;
  batches_rejected += r.registration.rejected ? 1 : 0;
  const SweepPlacement& placed = r.source.placement;
  placed_by_ins += placed.by == PlacedBy::kSourceNavigation ? 1U : 0U;
  placed_by_lidar += placed.by == PlacedBy::kLidarOdometry ? 1U : 0U;
  placed_by_fused += placed.by == PlacedBy::kFused ? 1U : 0U;
  if (placed.by != PlacedBy::kSourceNavigation) {
    odometry_degenerate += placed.degenerate ? 1U : 0U;
    odometry_unregistered += placed.registered ? 0U : 1U;
  }
  batches_empty += r.registration.points_sensed == 0 ? 1 : 0;
  log_duration_s = static_cast<double>(r.stamp_ns - first_stamp_ns) * 1e-9;
  times.read_ms.push_back(r.source.read_ms);
  times.registration_ms.push_back(r.registration.elapsed_ms);
  if (r.registration.counters.new_voxels > 0) {
    times.segmentation_ms.push_back(r.terrain.segmentation_ms);
    times.color_ms.push_back(r.terrain.color_ms);
    times.pdb_ms.push_back(r.terrain.pdb_ms);
    times.mdb_ms.push_back(r.terrain.mdb_ms);
  }
  if (r.terrain.color_mesh_ms > 0.0) times.color_mesh_ms.push_back(r.terrain.color_mesh_ms);
  if (r.terrain.images_used > 0) times.occlusion_ms.push_back(r.terrain.occlusion_ms);
  if (r.terrain.visibility_ms > 0.0) times.visibility_ms.push_back(r.terrain.visibility_ms);
  if (r.texture.jobs > 0) times.texture_ms.push_back(r.texture.paint_ms);
  voxels_occluded += r.terrain.voxels_occluded;
  vertex_views += r.terrain.vertex_views;
  vertex_views_occluded += r.terrain.vertex_views_occluded;
  texture_jobs += r.texture.jobs;
  views_seeing_nothing += r.terrain.views_seeing_nothing;
  texels_painted += r.texture.texels_painted;
  if (r.store.durable) {
    ++durable_batches;
    store_write_ms.push_back(r.store.write_ms);
    max_store_queue_depth = std::max(max_store_queue_depth, r.store.queue_depth);
    const SlowWrite slow{r.store.map_index, r.store.write_ms, r.store.queue_depth, r.store.textures, r.store.parts};
    const auto at = std::find_if(slowest_writes.begin(), slowest_writes.end(),
                                 [&](const SlowWrite& w) { return w.write_ms < slow.write_ms; });
    if (at != slowest_writes.end() || slowest_writes.size() < kSlowestWrites) slowest_writes.insert(at, slow);
    if (slowest_writes.size() > kSlowestWrites) slowest_writes.pop_back();
    paging = r.store.paging;
    max_resident_nodes = std::max(max_resident_nodes, paging.resident_nodes);
    max_resident_textures = std::max(max_resident_textures, paging.resident_textures);
  }
}

namespace {

using nlohmann::json;

json texture_json(const BuildSummary& s) {
  return {{"painter", s.painter},
          {"jobs", s.texture_jobs},
          {"texels_painted", s.texels_painted},
          {"textures", s.tdb_textures},
          {"tdb_bytes", s.tdb_bytes},
          {"observed_texels", s.tdb_observed_texels},
          {"raw_image_bytes", s.raw_image_bytes},
          {"tdb_to_image_ratio", s.raw_image_bytes > 0 ? static_cast<double>(s.tdb_bytes) / static_cast<double>(s.raw_image_bytes) : 0.0}};
}

json slow_write_json(const BuildSummary::SlowWrite& w) {
  return {{"map_index", w.map_index},
          {"write_ms", w.write_ms},
          {"queue_depth", w.queue_depth},
          {"voxels_ms", w.parts.voxels_ms},
          {"compact_ms", w.parts.compact_ms},
          {"compacted_nodes", w.parts.compacted_nodes},
          {"compacted_voxels", w.parts.compacted_voxels},
          {"colors_ms", w.parts.colors_ms},
          {"textures", w.textures},
          {"textures_ms", w.parts.textures_ms},
          {"commit_ms", w.parts.commit_ms}};
}

json store_json(const BuildSummary& s) {
  const PagingStats& paging = s.paging;
  const std::vector<double>& write_ms = s.store_write_ms;
  json store = {{"map", s.map_path},
                {"durable_batches", s.durable_batches},
                {"median_write_ms", median(write_ms)},
                {"max_write_ms", write_ms.empty() ? 0.0 : *std::max_element(write_ms.begin(), write_ms.end())},
                {"queue_high_water", s.store_queue_high_water},
                {"queue_full_waits", s.store_queue_waits},
                {"max_queue_depth", s.max_store_queue_depth},
                {"max_resident_nodes", s.max_resident_nodes},
                {"max_resident_textures", s.max_resident_textures},
                {"nodes_loaded", paging.nodes_loaded},
                {"nodes_evicted", paging.nodes_evicted},
                {"textures_loaded", paging.textures_loaded},
                {"textures_evicted", paging.textures_evicted},
                {"texture_writes_deferred", paging.textures_deferred},
                {"flag_bits_restored", paging.bits_restored},
                {"restore_reads", paging.restore_reads}};
  json slowest = json::array();
  for (const BuildSummary::SlowWrite& w : s.slowest_writes) slowest.push_back(slow_write_json(w));
  store["slowest_writes"] = slowest;
  return store;
}

// Memory over the drive: one sample per rss_mb entry, with what was measured beside it.
json rss_over_time_json(const BuildSummary& s) {
  json series = json::array();
  for (std::size_t i = 0; i < s.rss_mb.size(); ++i) {
    json sample = {{"t_s", s.rss_mb[i].first}, {"rss_mb", s.rss_mb[i].second}};
    if (i < s.heap_mb.size()) sample["heap_in_use_mb"] = s.heap_mb[i];
    if (i < s.embree_mb.size()) sample["embree_mb"] = s.embree_mb[i];
    if (i < s.residency.size()) {
      const BuildSummary::Residency& r = s.residency[i];
      sample["pdb_mb"] = r.pdb_mb;
      sample["mdb_mb"] = r.mdb_mb;
      sample["resident_nodes"] = r.nodes;
      sample["resident_textures"] = r.textures;
      sample["texture_queue_mb"] = r.texture_queue_mb;
      sample["keys_mb"] = r.keys_mb;
      sample["pending_mb"] = r.pending_mb;
    }
    series.push_back(sample);
  }
  return series;
}

json median_ms_json(const StageTimes& times) {
  return {{"read", median(times.read_ms)},
          {"registration", median(times.registration_ms)},
          {"segmentation", median(times.segmentation_ms)},
          {"color", median(times.color_ms)},
          {"pdb", median(times.pdb_ms)},
          {"mdb", median(times.mdb_ms)},
          {"color_mesh", median(times.color_mesh_ms)},
          {"occlusion", median(times.occlusion_ms)},
          {"visibility", median(times.visibility_ms)},
          {"texture", median(times.texture_ms)}};
}

}  // namespace

std::string BuildSummary::to_json() const {
  json j;
  // Totals.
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
  j["placed_by"] = {{"ins", placed_by_ins}, {"lidar", placed_by_lidar}, {"fused", placed_by_fused}};
  j["odometry"] = {{"degenerate", odometry_degenerate}, {"unregistered", odometry_unregistered}};
  j["nodes"] = nodes;
  j["ground_cells"] = ground_cells;
  j["warnings"] = warnings;
  j["voxels_occluded"] = voxels_occluded;
  j["vertex_views"] = vertex_views;
  j["vertex_views_occluded"] = vertex_views_occluded;
  j["images_seeing_no_ground"] = views_seeing_nothing;
  // Sections.
  j["texture"] = texture_json(*this);
  if (!map_path.empty()) j["store"] = store_json(*this);
  if (!rss_mb.empty()) {
    j["rss_over_time"] = rss_over_time_json(*this);
    // The flat-memory figure: the growth of resident memory after the first two minutes.
    double at2 = -1, peak = 0;
    for (const auto& [t, mb] : rss_mb) {
      if (t >= 120.0 && at2 < 0) at2 = mb;
      if (t >= 120.0) peak = std::max(peak, mb);
    }
    if (at2 >= 0) j["rss_growth_after_2_min_mb"] = peak - at2;
  }
  // Times.
  j["log_duration_s"] = log_duration_s;
  j["wall_s"] = wall_s;
  j["real_time_factor"] = real_time_factor();
  j["median_ms"] = median_ms_json(times);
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
      "color mesh %.2f, occlusion %.2f, visibility %.2f, texture %.2f\n"
      "  wall %.2f s: %.2fx real time\n",
      source.c_str(), frames, log_duration_s, static_cast<unsigned long long>(points_sensed),
      static_cast<unsigned long long>(voxels_registered), static_cast<unsigned long long>(ground_voxels),
      static_cast<unsigned long long>(nonground_voxels), static_cast<unsigned long long>(colored_voxels), nodes,
      ground_cells, batches_rejected, batches_dropped, batches_empty, static_cast<unsigned long long>(images_used),
      static_cast<unsigned long long>(images_skipped), warnings, median(times.read_ms), median(times.registration_ms),
      median(times.segmentation_ms), median(times.color_ms), median(times.pdb_ms), median(times.mdb_ms),
      median(times.color_mesh_ms), median(times.occlusion_ms), median(times.visibility_ms), median(times.texture_ms),
      wall_s, real_time_factor());
  std::string text = buf;
  if (placed_by_lidar + placed_by_fused > 0) {
    std::snprintf(buf, sizeof buf,
                  "  placed by: ins %zu, lidar odometry %zu, fused %zu batches; odometry degenerate %zu, "
                  "not registered %zu\n",
                  placed_by_ins, placed_by_lidar, placed_by_fused, odometry_degenerate, odometry_unregistered);
    text += buf;
  }
  const double hidden = vertex_views > 0 ? 100.0 * static_cast<double>(vertex_views_occluded) / static_cast<double>(vertex_views) : 0.0;
  std::snprintf(buf, sizeof buf,
                "  occlusion: %llu voxels took a lesser view or none; %.1f %% of vertex views hidden; %llu images saw "
                "no ground\n",
                static_cast<unsigned long long>(voxels_occluded), hidden,
                static_cast<unsigned long long>(views_seeing_nothing));
  text += buf;
  if (!painter.empty()) {
    std::snprintf(buf, sizeof buf,
                  "  textures (%s): %llu jobs, %llu texels painted; TDB %zu nodes, %.1f MB (%.1f %% observed) for %.1f MB of "
                  "images (%.1f %%)\n",
                  painter.c_str(), static_cast<unsigned long long>(texture_jobs),
                  static_cast<unsigned long long>(texels_painted), tdb_textures, static_cast<double>(tdb_bytes) / 1e6,
                  tdb_textures > 0 ? 100.0 * static_cast<double>(tdb_observed_texels) / (static_cast<double>(tdb_textures) * kTextureTexels) : 0.0,
                  static_cast<double>(raw_image_bytes) / 1e6,
                  raw_image_bytes > 0 ? 100.0 * static_cast<double>(tdb_bytes) / static_cast<double>(raw_image_bytes) : 0.0);
    text += buf;
  }
  if (!map_path.empty()) {
    std::snprintf(buf, sizeof buf,
                  "  store %s: %zu batches durable; write %.2f ms median, %.0f ms at most, queue high water %zu, "
                  "%zu waits for the writer; resident at most %zu "
                  "nodes, %zu textures; %zu nodes and %zu textures read back, %zu flag-map bits restored; %zu texture "
                  "writes put off (writer behind)\n",
                  map_path.c_str(), durable_batches, median(store_write_ms),
                  store_write_ms.empty() ? 0.0 : *std::max_element(store_write_ms.begin(), store_write_ms.end()),
                  store_queue_high_water, store_queue_waits, max_resident_nodes,
                  max_resident_textures, paging.nodes_loaded, paging.textures_loaded, paging.bits_restored,
                  paging.textures_deferred);
    text += buf;
  }
  if (!rss_mb.empty()) {
    std::snprintf(buf, sizeof buf, "  resident memory: %.0f MB at %.0f s, %.0f MB at the end (%.0f s)\n", rss_mb.front().second,
                  rss_mb.front().first, rss_mb.back().second, rss_mb.back().first);
    text += buf;
  }
  return text;
}

std::string format_build_line(const BatchReport& r, std::int64_t first_stamp_ns, std::uint64_t voxels_total) {
  char buf[400];
  if (r.registration.rejected) {
    std::snprintf(buf, sizeof buf, "batch %5zu  t %7.2f s  REJECTED (pose sanity): %zu points not registered", r.index,
                  static_cast<double>(r.stamp_ns - first_stamp_ns) * 1e-9, r.registration.points_rejected);
    return buf;
  }
  std::snprintf(
      buf, sizeof buf,
      "batch %5zu  t %7.2f s  points %7zu  new %6llu  total %8llu  ground %6zu  nonground %6zu  colored %6zu  painted %6zu  "
      "read %6.2f  reg %5.2f  seg %5.3f  color %5.3f  pdb %5.3f  mdb %5.3f  cmesh %5.2f  occl %5.2f  vis %5.2f  "
      "tex %zu/%6.2f ms",
      r.index, static_cast<double>(r.stamp_ns - first_stamp_ns) * 1e-9, r.registration.points_sensed,
      static_cast<unsigned long long>(r.registration.counters.new_voxels), static_cast<unsigned long long>(voxels_total), r.terrain.ground, r.terrain.nonground, r.terrain.colored,
      r.terrain.vertices_painted, r.source.read_ms, r.registration.elapsed_ms, r.terrain.segmentation_ms, r.terrain.color_ms,
      r.terrain.pdb_ms, r.terrain.mdb_ms, r.terrain.color_mesh_ms, r.terrain.occlusion_ms, r.terrain.visibility_ms,
      r.texture.jobs, r.texture.paint_ms);
  return buf;
}

}  // namespace terrascope
