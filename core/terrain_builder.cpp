#include "core/terrain_builder.hpp"

#include <chrono>

namespace terrascope {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

TerrainBuilder::TerrainBuilder(TerrainConfig config)
    : config_(config), segmenter_(config.segmentation), mdb_(config.mesh) {}

TerrainBatchStats TerrainBuilder::add(const SensorBatch& batch, const BatchRegistration& registration,
                                      const Trajectory& trajectory, Diagnostics* diagnostics,
                                      std::vector<VoxelClass>* classes_out) {
  TerrainBatchStats stats;
  stats.index = batch.index;

  // Views: this batch's images, or the latest ones while they are recent enough (cameras run
  // slower than the LiDAR; the world the voxels sample does not move).
  if (config_.color && !batch.images.empty()) {
    BatchViews views(batch, trajectory, diagnostics);
    stats.images_skipped = views.images_skipped();
    if (!views.empty()) latest_views_ = std::move(views);
  }
  const BatchViews* views = nullptr;
  if (latest_views_ && batch.stamp_ns - latest_views_->stamp_ns() <= config_.max_image_age_ns &&
      latest_views_->stamp_ns() - batch.stamp_ns <= config_.max_image_age_ns) {
    views = &*latest_views_;
    stats.images_used = views->views();
  }

  const std::vector<NewVoxel>& voxels = registration.voxels;
  if (classes_out != nullptr) classes_out->clear();
  if (!voxels.empty()) {
    auto t0 = Clock::now();
    const Eigen::Vector3d sensor = registration.T_world_lidar
                                       ? registration.T_world_lidar->translation()
                                       : Eigen::Vector3d(voxels[0].x_m, voxels[0].y_m, voxels[0].z_m);
    const std::vector<VoxelClass> classes = segmenter_.classify(voxels, sensor, &mdb_, &stats.segmentation);
    stats.segmentation_ms = ms_since(t0);

    t0 = Clock::now();
    std::vector<ColoredVoxel> colored(voxels.size());
    for (std::size_t i = 0; i < voxels.size(); ++i) {
      const NewVoxel& v = voxels[i];
      ColoredVoxel& c = colored[i];
      c.key = v.key;
      c.x_m = v.x_m, c.y_m = v.y_m, c.z_m = v.z_m;
      c.intensity = v.intensity;
      c.stamp_ns = v.stamp_ns;
      c.cls = classes[i];
      if (views == nullptr) continue;
      if (const auto view = views->best_view({v.x_m, v.y_m, v.z_m})) {
        c.r = view->rgb[0], c.g = view->rgb[1], c.b = view->rgb[2];
        c.color_quality = view->quality;
        const auto cam = static_cast<std::size_t>(view->camera_index);
        if (colored_by_camera_.size() <= cam) colored_by_camera_.resize(cam + 1, 0);
        ++colored_by_camera_[cam];
        ++stats.colored;
      }
    }
    stats.uncolored = voxels.size() - stats.colored;
    stats.color_ms = ms_since(t0);

    t0 = Clock::now();
    for (const ColoredVoxel& c : colored) {
      if (c.cls != VoxelClass::kGround) pdb_.add(c);
    }
    stats.pdb_ms = ms_since(t0);

    t0 = Clock::now();
    const std::size_t nodes_before = mdb_.nodes().size();
    for (const ColoredVoxel& c : colored) {
      if (c.cls == VoxelClass::kGround) mdb_.add(c);
    }
    stats.nodes_created = mdb_.nodes().size() - nodes_before;
    stats.mdb_ms = ms_since(t0);
    if (classes_out != nullptr) *classes_out = classes;
    stats.ground = stats.segmentation.ground;
    stats.nonground = stats.segmentation.nonground;
  }

  // The color mesh: vertices the new images see (only when there are new images).
  if (views != nullptr && !batch.images.empty()) {
    const auto t0 = Clock::now();
    ++camera_batches_;
    stats.vertices_painted = paint_color_mesh(*views);
    stats.color_mesh_ms = ms_since(t0);
  }
  return stats;
}

std::size_t TerrainBuilder::paint_color_mesh(const BatchViews& views) {
  const std::vector<Eigen::Vector3f> centers = views.centers_m();
  const std::vector<Eigen::Vector3f> forwards = views.forwards();
  const auto range = static_cast<float>(config_.color_range_m);
  const auto node_m = static_cast<float>(kNodeCells * config_.mesh.cell_size_m);
  std::size_t painted = 0;
  std::vector<NodeKey> keys;
  keys.reserve(mdb_.nodes().size());
  for (const auto& [key, node] : mdb_.nodes()) keys.push_back(key);
  for (const NodeKey& key : keys) {
    GroundNode& node = *mdb_.find(key);
    // Skip nodes whose square lies farther than the range from every camera.
    const Eigen::Vector2f lo(static_cast<float>(key.x) * node_m, static_cast<float>(key.y) * node_m);
    // …and nodes wholly behind every camera (in plan: all four corners behind its axis).
    bool near = false;
    for (std::size_t v = 0; v < centers.size() && !near; ++v) {
      const Eigen::Vector2f c = centers[v].head<2>();
      const Eigen::Vector2f nearest = c.cwiseMax(lo).cwiseMin(lo + Eigen::Vector2f::Constant(node_m));
      if ((nearest - c).norm() > range) continue;
      const Eigen::Vector2f f = forwards[v].head<2>();
      bool ahead = f.norm() < 0.1F;  // a camera looking (nearly) straight down: no plan test
      for (const Eigen::Vector2f& corner :
           {lo, Eigen::Vector2f(lo.x() + node_m, lo.y()), Eigen::Vector2f(lo.x(), lo.y() + node_m),
            Eigen::Vector2f(lo.x() + node_m, lo.y() + node_m)}) {
        ahead = ahead || f.dot(corner - c) > -3.0F;  // a margin for cameras pitched far down
      }
      near = ahead;
    }
    if (!near) continue;
    const CellKey origin = first_cell(key);
    bool changed = false;
    for (int i = 0; i < kNodeCellCount; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (!node.measured(i)) continue;
      const CellKey cell{origin.x + i % kNodeCells, origin.y + i / kNodeCells};
      const Eigen::Vector2f xy = mdb_.cell_center_m(cell);
      const Eigen::Vector3f p(xy.x(), xy.y(), node.height_m[u]);
      bool in_view = false;  // within range and in front of some camera
      for (std::size_t v = 0; v < centers.size() && !in_view; ++v) {
        const Eigen::Vector3f d = p - centers[v];
        in_view = d.squaredNorm() <= range * range && d.dot(forwards[v]) > 0.0F;
      }
      if (!in_view) continue;
      const auto view = views.best_view(p);
      if (!view || view->quality <= node.color_quality[u]) continue;
      node.rgb[u] = view->rgb;
      node.color_quality[u] = view->quality;
      changed = true;
      ++painted;
    }
    if (changed) mdb_.mark_changed(node);
  }
  return painted;
}

}  // namespace terrascope
