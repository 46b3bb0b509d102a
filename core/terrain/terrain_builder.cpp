#include "core/terrain/terrain_builder.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include "core/terrain/texture_job_inputs.hpp"

namespace terrascope {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr int kGridBorder = 1;  // TextureJob grids: the node's vertices and one more all round
static_assert(kNodeCells + 2 * kGridBorder == kJobGridSide);

}  // namespace

TerrainBuilder::TerrainBuilder(TerrainConfig config)
    : config_(config), segmenter_(config_.segmentation), mdb_(config_.mesh), occlusion_(config_.occluders) {}

TerrainBatchStats TerrainBuilder::add(const SensorBatch& batch, const BatchRegistration& registration,
                                      const Trajectory& trajectory, Diagnostics* diagnostics,
                                      std::vector<VoxelClass>* classes_out) {
  TerrainBatchStats stats;
  stats.index = batch.index;

  // 1. Views: this batch's images, or the latest ones while they are recent enough (cameras
  // run slower than the LiDAR; the world the voxels sample does not move).
  const bool new_images = config_.color && !batch.images.empty() && take_images(batch, trajectory, diagnostics, stats);
  const BatchViews* views = recent_views(batch.stamp_ns, stats);

  // 2. Ground segmentation, then the mesh (uncolored): the occlusion scene needs this batch's
  // ground.
  if (classes_out != nullptr) classes_out->clear();
  std::vector<GroundSlot> ground_slots;  // where each ground voxel went
  std::vector<ColoredVoxel> colored(registration.voxels.size());
  if (!registration.voxels.empty()) {
    classify(registration, colored, stats, classes_out);
    ground_slots = add_ground(colored, stats);
  }

  // 3. The nodes in view and the occluders around them.
  std::vector<NodeKey> in_view;
  if (views != nullptr) {
    in_view = nodes_in_view(*views);
    stats.nodes_in_view = in_view.size();
    if (config_.occlusion) update_occlusion(in_view, colored, stats);
  }

  // 4. Voxel colors, then the PDB and the ground voxels' colors.
  if (!colored.empty()) color_and_add_voxels(colored, views, ground_slots, stats);

  // 5. Vertex visibility, the color mesh and texture jobs when new images arrived. (Repainting
  // the nodes whose mesh changed from the latest images between camera frames cost 4× the
  // texture work on the simulator — cameras at 2 Hz, the LiDAR at 10 Hz — for ground that the
  // next images see better anyway.)
  if (views != nullptr && new_images) {
    const auto t0 = Clock::now();
    paint_views(*views, in_view, stats);
    stats.visibility_ms = ms_since(t0);
  }
  // 6. Memory: the MDB keeps only the mesh unless asked to keep the ground voxels; the batch's
  // voxels stay for batch_voxels().
  if (!config_.keep_ground_voxels) {
    for (const auto& [node, index] : ground_slots) {
      if (node->voxels.capacity() > 0) std::vector<ColoredVoxel>().swap(node->voxels);
    }
  }
  batch_voxels_ = std::move(colored);
  stats.pdb_bytes = pdb_.memory_bytes();
  stats.mdb_bytes = mdb_.memory_bytes();
  return stats;
}

bool TerrainBuilder::take_images(const SensorBatch& batch, const Trajectory& trajectory, Diagnostics* diagnostics,
                                 TerrainBatchStats& stats) {
  BatchViews views(batch, trajectory, diagnostics);
  stats.images_skipped = views.images_skipped();
  if (views.empty()) return false;
  for (const CameraView& v : views.all()) raw_image_bytes_ += v.bgr.total() * v.bgr.elemSize();
  latest_views_ = std::move(views);
  latest_images_.reset();
  ++camera_batches_;
  return true;
}

const BatchViews* TerrainBuilder::recent_views(std::int64_t stamp_ns, TerrainBatchStats& stats) const {
  if (!latest_views_ || stamp_ns - latest_views_->stamp_ns() > config_.max_image_age_ns ||
      latest_views_->stamp_ns() - stamp_ns > config_.max_image_age_ns) {
    return nullptr;
  }
  stats.images_used = latest_views_->views();
  return &*latest_views_;
}

void TerrainBuilder::classify(const BatchRegistration& registration, std::vector<ColoredVoxel>& colored,
                              TerrainBatchStats& stats, std::vector<VoxelClass>* classes_out) {
  const std::vector<NewVoxel>& voxels = registration.voxels;
  const auto t0 = Clock::now();
  const Eigen::Vector3d sensor = registration.T_world_lidar
                                     ? registration.T_world_lidar->translation()
                                     : Eigen::Vector3d(voxels[0].x_m, voxels[0].y_m, voxels[0].z_m);
  const std::vector<VoxelClass> classes = segmenter_.classify(voxels, sensor, &mdb_, &stats.segmentation);
  stats.segmentation_ms = ms_since(t0);
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const NewVoxel& v = voxels[i];
    ColoredVoxel& c = colored[i];
    c.key = v.key;
    c.x_m = v.x_m, c.y_m = v.y_m, c.z_m = v.z_m;
    c.intensity = v.intensity;
    c.stamp_ns = v.stamp_ns;
    c.cls = classes[i];
  }
  if (classes_out != nullptr) *classes_out = classes;
  stats.ground = stats.segmentation.ground;
  stats.nonground = stats.segmentation.nonground;
}

std::vector<TerrainBuilder::GroundSlot> TerrainBuilder::add_ground(std::span<const ColoredVoxel> voxels,
                                                                   TerrainBatchStats& stats) {
  const auto t0 = Clock::now();
  std::vector<GroundSlot> ground_slots;
  const std::size_t nodes_before = mdb_.nodes().size();
  for (const ColoredVoxel& c : voxels) {
    if (c.cls != VoxelClass::kGround) continue;
    GroundNode& node = mdb_.add(c);
    ground_slots.emplace_back(&node, node.voxels.size() - 1);
  }
  stats.nodes_created = mdb_.nodes().size() - nodes_before;
  stats.mdb_ms = ms_since(t0);
  return ground_slots;
}

void TerrainBuilder::update_occlusion(std::span<const NodeKey> in_view, std::span<const ColoredVoxel> voxels,
                                      TerrainBatchStats& stats) {
  const auto t0 = Clock::now();
  std::vector<ColoredVoxel> new_nonground;
  for (const ColoredVoxel& c : voxels) {
    if (c.cls != VoxelClass::kGround) new_nonground.push_back(c);
  }
  occlusion_.update(in_view, pdb_, mdb_, new_nonground);
  stats.occlusion = occlusion_.stats();
  stats.occlusion_ms = ms_since(t0);
}

void TerrainBuilder::color_and_add_voxels(std::vector<ColoredVoxel>& colored, const BatchViews* views,
                                  std::span<const GroundSlot> ground_slots, TerrainBatchStats& stats) {
  auto t0 = Clock::now();
  if (views != nullptr) color_voxels(colored, *views, stats);
  stats.uncolored = colored.size() - stats.colored;
  stats.color_ms = ms_since(t0);

  t0 = Clock::now();
  for (const ColoredVoxel& c : colored) {
    if (c.cls != VoxelClass::kGround) pdb_.add(c);
  }
  stats.pdb_ms = ms_since(t0);

  // The ground voxels' colors: into the node's voxel list (exports) and, for a cell's top
  // voxel, the color-mesh vertex.
  t0 = Clock::now();
  std::size_t slot = 0;
  for (const ColoredVoxel& c : colored) {
    if (c.cls != VoxelClass::kGround) continue;
    const auto [node, index] = ground_slots[slot++];
    if (c.color_quality == 0) continue;
    node->voxels[index] = c;
    const int cell = cell_index_in_node(CellKey{c.key.x, c.key.y});
    if (node->height_m[static_cast<std::size_t>(cell)] == c.z_m) mdb_.offer_color({c.key.x, c.key.y}, {c.r, c.g, c.b}, c.color_quality);
  }
  stats.mdb_ms += ms_since(t0);
}

void TerrainBuilder::evict(NodeKey key) {
  pdb_.remove(key);
  mdb_.remove(key);
}
void TerrainBuilder::restore(std::span<const ColoredVoxel> voxels, bool nonground,
                             const std::function<void(GroundNode&)>& set_colors) {
  GroundNode* node = nullptr;
  for (const ColoredVoxel& v : voxels) {
    if (v.cls == VoxelClass::kGround) {
      node = &mdb_.add(v);
    } else if (nonground) {
      pdb_.add(v);
    }
  }
  if (node == nullptr) return;
  if (set_colors) {
    set_colors(*node);
    mdb_.mark_changed(*node);
  }
  if (!config_.keep_ground_voxels) std::vector<ColoredVoxel>().swap(node->voxels);
}

void TerrainBuilder::load_nonground(std::span<const ColoredVoxel> voxels) {
  for (const ColoredVoxel& v : voxels) {
    if (v.cls != VoxelClass::kGround) pdb_.add(v);
  }
}

std::vector<NodeKey> TerrainBuilder::nodes_in_view(const BatchViews& views) const {
  const std::vector<Eigen::Vector3f> centers = views.centers_m();
  const std::vector<Eigen::Vector3f> forwards = views.forwards();
  const auto range = static_cast<float>(config_.color_range_m);
  const auto node_m = static_cast<float>(kNodeCells * config_.mesh.cell_size_m);
  std::vector<NodeKey> keys;
  for (const auto& [key, node] : mdb_.nodes()) {
    const Eigen::Vector2f lo(static_cast<float>(key.x) * node_m, static_cast<float>(key.y) * node_m);
    bool near = false;
    for (std::size_t v = 0; v < centers.size() && !near; ++v) {
      // Within range of the camera…
      const Eigen::Vector2f c = centers[v].head<2>();
      const Eigen::Vector2f nearest = c.cwiseMax(lo).cwiseMin(lo + Eigen::Vector2f::Constant(node_m));
      if ((nearest - c).norm() > range) continue;
      // …and not wholly behind it (in plan: all four corners behind its axis).
      const Eigen::Vector2f f = forwards[v].head<2>();
      bool ahead = f.norm() < 0.1F;  // a camera looking (nearly) straight down: no plan test
      for (const Eigen::Vector2f& corner :
           {lo, Eigen::Vector2f(lo.x() + node_m, lo.y()), Eigen::Vector2f(lo.x(), lo.y() + node_m),
            Eigen::Vector2f(lo.x() + node_m, lo.y() + node_m)}) {
        ahead = ahead || f.dot(corner - c) > -3.0F;  // a margin for cameras pitched far down
      }
      near = ahead;
    }
    if (near) keys.push_back(key);
  }
  std::sort(keys.begin(), keys.end());  // a deterministic order for the jobs
  return keys;
}

void TerrainBuilder::color_voxels(std::vector<ColoredVoxel>& voxels, const BatchViews& views,
                                  TerrainBatchStats& stats) {
  const std::vector<CameraView>& all = views.all();
  std::atomic<std::size_t> occluded{0};
  std::vector<std::size_t> colored_by(all.size(), 0);
  std::mutex mutex;
  pool_.parallel_for(voxels.size(), 256, [&](std::size_t begin, std::size_t end) {
    std::size_t hidden = 0;
    std::vector<std::size_t> by(all.size(), 0);
    for (std::size_t i = begin; i < end; ++i) {
      ColoredVoxel& c = voxels[i];
      const Eigen::Vector3f p(c.x_m, c.y_m, c.z_m);
      std::uint32_t mask = ~0U;
      // The best view that nothing hides; each hidden one is struck off and the next tried.
      for (std::size_t tries = 0; tries < all.size(); ++tries) {
        const auto view = views.best_view(p, mask);
        if (!view) break;
        const CameraView& cam = all[static_cast<std::size_t>(view->view_index)];
        if (config_.occlusion && !occlusion_.clear(p, cam.center_world_m, config_.voxel_skip_m, config_.voxel_skip_m, config_.camera_skip_m)) {
          mask &= ~(1U << view->view_index);
          ++hidden;
          continue;
        }
        c.r = view->rgb[0], c.g = view->rgb[1], c.b = view->rgb[2];
        c.color_quality = view->quality;
        ++by[static_cast<std::size_t>(view->view_index)];
        break;
      }
    }
    occluded.fetch_add(hidden);
    const std::lock_guard lock(mutex);
    for (std::size_t v = 0; v < by.size(); ++v) colored_by[v] += by[v];
  });
  stats.voxels_occluded = occluded.load();
  for (std::size_t v = 0; v < all.size(); ++v) {
    const auto cam = static_cast<std::size_t>(all[v].camera_index);
    if (colored_by_camera_.size() <= cam) colored_by_camera_.resize(cam + 1, 0);
    colored_by_camera_[cam] += colored_by[v];
    stats.colored += colored_by[v];
  }
}

void TerrainBuilder::paint_views(const BatchViews& views, std::span<const NodeKey> in_view, TerrainBatchStats& stats) {
  const std::size_t n_views = std::min<std::size_t>(views.all().size(), kMaxJobViews);
  const bool make_jobs = config_.texture_jobs;
  if (make_jobs && !latest_images_) latest_images_ = texture_images(views, next_images_id_++);
  std::uint32_t views_seeing = 0;  // bit v: view v sees some vertex
  for (const NodeKey& key : in_view) {
    // 1. The node's grid of heights; 2. which views see each vertex; 3. the color mesh.
    TextureJob job = job_grid(key);
    views_seeing |= vertex_visibility(job, views, n_views, stats);
    paint_color_mesh(job, views, stats);

    // 4. A texture job where some view sees some vertex.
    if (!make_jobs) continue;
    if (std::none_of(job.visibility.begin(), job.visibility.end(), [](std::uint32_t m) { return m != 0U; })) continue;
    set_job_views(job, std::span(views.all()).first(n_views), first_cell(key), config_.mesh.cell_size_m);
    job.images = latest_images_;
    jobs_.push_back(std::move(job));
    ++stats.texture_jobs;
  }
  for (std::size_t v = 0; v < n_views; ++v) stats.views_seeing_nothing += ((views_seeing >> v) & 1U) == 0U ? 1U : 0U;
}

TextureJob TerrainBuilder::job_grid(NodeKey key) const {
  TextureJob job;
  job.key = key;
  job.cell_size_m = static_cast<float>(config_.mesh.cell_size_m);
  job.range_m = static_cast<float>(config_.color_range_m);
  job.max_rise_m = static_cast<float>(config_.mesh.max_triangle_rise_m);
  job.heights.resize(kJobGridVertices);
  job.visibility.assign(kJobGridVertices, 0U);
  mdb_.height_grid(key, kGridBorder, job.heights, kNoHeight);
  if (config_.texture_height_smoothing_cells > 0) smooth_job_heights(job.heights, config_.texture_height_smoothing_cells);
  return job;
}

std::uint32_t TerrainBuilder::vertex_visibility(TextureJob& job, const BatchViews& views, std::size_t n_views,
                                                TerrainBatchStats& stats) {
  const std::vector<CameraView>& all = views.all();
  const float range = job.range_m;
  const float reach2 = (range + 1.0F) * (range + 1.0F);  // a vertex a little beyond range still bounds texels within it
  const CellKey origin = first_cell(job.key);
  std::atomic<std::size_t> seen{0}, hidden{0};
  std::atomic<std::uint32_t> views_seeing{0};
  // Per vertex and view: in range, projected into the image (with a margin) and not hidden.
  pool_.parallel_for(kJobGridSide, 8, [&](std::size_t begin, std::size_t end) {
    std::size_t local_seen = 0, local_hidden = 0;
    std::uint32_t local_views = 0;
    for (auto gy = static_cast<int>(begin); gy < static_cast<int>(end); ++gy) {
      for (int gx = 0; gx < kJobGridSide; ++gx) {
        const auto i = static_cast<std::size_t>(gy * kJobGridSide + gx);
        const float z = job.heights[i];
        if (!(z > kNoHeight)) continue;
        const Eigen::Vector2f xy = mdb_.cell_center_m({origin.x + gx - kGridBorder, origin.y + gy - kGridBorder});
        const Eigen::Vector3f p(xy.x(), xy.y(), z);
        std::uint32_t mask = 0;
        for (std::size_t v = 0; v < n_views; ++v) {
          const CameraView& cam = all[v];
          if ((p - cam.center_world_m).squaredNorm() > reach2) continue;
          const Eigen::Vector3f q = cam.P.leftCols<3>() * p + cam.P.col(3);
          if (!(q.z() > 1e-3F)) continue;
          const float mu = config_.image_margin * static_cast<float>(cam.bgr.cols);
          const float mv = config_.image_margin * static_cast<float>(cam.bgr.rows);
          const float u = q.x() / q.z(), w = q.y() / q.z();
          if (!(u >= -mu && w >= -mv && u <= static_cast<float>(cam.bgr.cols - 1) + mu &&
                w <= static_cast<float>(cam.bgr.rows - 1) + mv)) {
            continue;
          }
          ++local_seen;
          if (config_.occlusion &&
              !occlusion_.clear(p + Eigen::Vector3f(0, 0, config_.vertex_lift_m), cam.center_world_m, 0.0F,
                                config_.mesh_skip_m, config_.camera_skip_m)) {
            ++local_hidden;
            continue;
          }
          mask |= 1U << v;
        }
        job.visibility[i] = mask;
        local_views |= mask;
      }
    }
    views_seeing.fetch_or(local_views);
    seen.fetch_add(local_seen);
    hidden.fetch_add(local_hidden);
  });
  stats.vertex_views += seen.load();
  stats.vertex_views_occluded += hidden.load();
  return views_seeing.load();
}

void TerrainBuilder::paint_color_mesh(const TextureJob& job, const BatchViews& views, TerrainBatchStats& stats) {
  // The node's measured vertices, from the cameras that see them.
  const std::vector<CameraView>& all = views.all();
  const float range = job.range_m;
  const CellKey origin = first_cell(job.key);
  GroundNode& node = *mdb_.find(job.key);
  const auto t_color = Clock::now();
  bool painted = false;
  for (int i = 0; i < kNodeCellCount; ++i) {
    if (!node.measured(i)) continue;
    const int lx = i % kNodeCells, ly = i / kNodeCells;
    const std::uint32_t mask =
        job.visibility[static_cast<std::size_t>((ly + kGridBorder) * kJobGridSide + lx + kGridBorder)];
    if (mask == 0U) continue;
    const auto u = static_cast<std::size_t>(i);
    const Eigen::Vector2f xy = mdb_.cell_center_m({origin.x + lx, origin.y + ly});
    const Eigen::Vector3f p(xy.x(), xy.y(), node.height_m[u]);
    const auto view = views.best_view(p, mask);
    if (!view || view->quality <= node.color_quality[u]) continue;
    const CameraView& cam = all[static_cast<std::size_t>(view->view_index)];
    if ((p - cam.center_world_m).squaredNorm() > range * range) continue;
    node.rgb[u] = view->rgb;
    node.color_quality[u] = view->quality;
    painted = true;
    ++stats.vertices_painted;
  }
  if (painted) mdb_.mark_changed(node);
  stats.color_mesh_ms += ms_since(t_color);
}

}  // namespace terrascope
