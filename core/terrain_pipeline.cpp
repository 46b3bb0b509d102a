#include "core/terrain_pipeline.hpp"

#include <algorithm>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include "core/allocator_tuning.hpp"
#include "core/bounded_queue.hpp"

namespace terrascope {
namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct ReadBatch {
  SensorBatch batch;
  double read_ms = 0.0;
};

struct TextureWork {
  std::optional<BatchReport> report;  // none: the final flush
  std::vector<TextureJob> jobs;
  std::optional<StoreBatch> store;
};

struct StoreWork {
  std::optional<BatchReport> report;
  StoreBatch batch;
};

TerrainConfig terrain_config(const PipelineConfig& config) {
  TerrainConfig terrain = config.terrain;
  terrain.texture_jobs = terrain.texture_jobs && static_cast<bool>(config.make_painter);
  if (config.store) terrain.keep_ground_voxels = false;  // the store keeps them; memory stays flat
  return terrain;
}

// The first exception of any stage; later ones are consequences.
class FirstError {
 public:
  void capture() {
    const std::lock_guard lock(mutex_);
    if (!error_) error_ = std::current_exception();
  }
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::mutex mutex_;
  std::exception_ptr error_;
};

// The viewer's copy of what the terrain stage just changed.
std::shared_ptr<TerrainDelta> make_delta(const SensorBatch& batch, const BatchRegistration& r, TerrainBuilder& terrain) {
  auto delta = std::make_shared<TerrainDelta>();
  delta->batch_index = batch.index;
  delta->stamp_ns = batch.stamp_ns;
  delta->T_world_lidar = r.T_world_lidar;
  for (const ColoredVoxel& v : terrain.batch_voxels()) {
    if (v.cls == VoxelClass::kGround) {
      ++delta->ground_voxels;
    } else {
      delta->nonground.push_back(v);
    }
  }
  // A node's mesh closes the strip to its +x, +y and +x+y neighbours with their border
  // vertices, so a changed node also changes the meshes of its -x, -y and -x-y neighbours.
  std::vector<NodeKey> keys;
  for (const NodeKey key : terrain.mdb().take_dirty()) {
    for (const NodeKey k : {key, NodeKey{key.x - 1, key.y}, NodeKey{key.x, key.y - 1}, NodeKey{key.x - 1, key.y - 1}}) {
      if (terrain.mdb().find(k) != nullptr && std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
  }
  for (const NodeKey key : keys) delta->meshes.push_back(terrain.mdb().build_mesh(key));
  delta->images = batch.images;
  delta->nav = batch.nav;
  if (!r.T_world_lidar) delta->sweep = batch.lidar.points;
  return delta;
}

// A painted texture joins its batch's delta; a node painted twice in one batch keeps the last.
void add_texture(BatchReport& report, const NodeTexture& texture) {
  auto& textures = report.delta->textures;
  auto texels = std::make_shared<const std::vector<std::uint32_t>>(texture.texels);
  for (TextureUpdate& t : textures) {
    if (t.key == texture.key) {
      t = {texture.key, texture.revision, std::move(texels)};
      return;
    }
  }
  textures.push_back({texture.key, texture.revision, std::move(texels)});
}

}  // namespace

TerrainPipeline::Opened TerrainPipeline::open_store(PipelineConfig config) {
  Opened opened{std::move(config), nullptr};
  if (!opened.config.store) return opened;
  const StoreConfig& sc = *opened.config.store;
  opened.writer = std::make_unique<MapStore>(sc.path, MapOpen::kWrite);
  MapStore& store = *opened.writer;
  auto text = [](double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.9g", v);
    return std::string(buffer);
  };
  // A map continues only with the grid it was made with, around the same anchor.
  const std::string voxel = text(opened.config.registration.flag_map.voxel_size_m);
  const std::string cell = text(opened.config.terrain.mesh.cell_size_m);
  if (const auto stored = store.meta("voxel_size_m"); stored && *stored != voxel) {
    throw StoreError(sc.path.string() + ": the map was made with " + *stored + " m voxels, not " + voxel + " m");
  }
  if (const auto stored = store.meta("cell_size_m"); stored && *stored != cell) {
    throw StoreError(sc.path.string() + ": the map was made with " + *stored + " m cells, not " + cell + " m");
  }
  store.set_meta("voxel_size_m", voxel);
  store.set_meta("cell_size_m", cell);
  if (opened.config.make_painter) store.set_meta("textures", "on");
  if (const std::optional<Geodetic> anchor = store.anchor()) opened.config.registration.anchor = anchor;
  store.set_texture_version_period(sc.texture_version_period_ns);
  store.set_texture_codec(sc.texture_codec);
  store.begin_session(sc.source_name);
  return opened;
}

TerrainPipeline::TerrainPipeline(BatchSource& source, PipelineConfig config)
    : TerrainPipeline(source, open_store(std::move(config))) {}

TerrainPipeline::TerrainPipeline(BatchSource& source, Opened opened)
    : source_(source),
      config_(std::move(opened.config)),
      registration_(config_.registration),
      terrain_(terrain_config(config_)),
      writer_(std::move(opened.writer)) {
  if (writer_) {
    first_map_index_ = writer_->next_batch_index();
    anchor_stored_ = writer_->anchor().has_value();
    committed_.store(first_map_index_ - 1);
  }
}

TerrainPipeline::~TerrainPipeline() = default;

PipelineTotals TerrainPipeline::run(const std::function<void(const BatchReport&)>& on_batch) {
  const auto t_start = Clock::now();
  const OverflowPolicy policy =
      config_.mode == SourceMode::kLive ? OverflowPolicy::kDropOldest : OverflowPolicy::kBlock;
  BoundedQueue<ReadBatch> batches(config_.queue_capacity, policy);
  BoundedQueue<BatchReport> reports(64);  // small records; lossless
  const bool texturing = static_cast<bool>(config_.make_painter);
  const bool storing = writer_ != nullptr;
  BoundedQueue<TextureWork> texture_work(config_.texture_queue_capacity);  // lossless: jobs are small
  BoundedQueue<StoreWork> store_work(storing ? config_.store->queue_capacity : 1);
  std::string painter_name;
  std::atomic<std::size_t> texture_bytes_queued{0};  // texture copies handed to the writer, not yet written
  FirstError error;
  // A stage failed: keep its error, stop the source and unblock every queue.
  auto fail = [&] {
    error.capture();
    failed_.store(true);
    stop_.store(true);
    source_.interrupt();
    batches.close();
    texture_work.close();
    store_work.close();
  };
  // Where a stage's finished batch goes next: the texture stage, the store, or the reports.
  auto to_store_or_reports = [&](std::optional<BatchReport> report, std::optional<StoreBatch> batch) {
    if (storing) return store_work.push({std::move(report), std::move(*batch)});
    return !report || reports.push(std::move(*report));
  };
  const std::size_t count = config_.max_batches > 0 ? config_.max_batches : SIZE_MAX;
  const PagingConfig paging = [&] {
    PagingConfig p = storing ? config_.store->paging : PagingConfig{};
    p.node_size_m = kNodeCells * config_.terrain.mesh.cell_size_m;
    return p;
  }();

  std::thread source_thread([&] {
    try {
      for (std::size_t i = 0; i < count && !stop_.load(); ++i) {
        const auto t0 = Clock::now();
        std::optional<SensorBatch> batch = source_.next(i);
        if (!batch) break;  // the end of the log, or of the live stream
        ReadBatch item{std::move(*batch), 0.0};
        item.read_ms = ms_between(t0, Clock::now());
        if (!batches.push(std::move(item))) break;
      }
    } catch (...) {
      error.capture();
    }
    batches.close();
  });

  std::thread terrain_thread([&] {
    try {
      std::optional<TerrainPager> pager;
      if (storing) {
        pager.emplace(terrain_, std::make_unique<MapStore>(config_.store->path, MapOpen::kRead), committed_, failed_,
                      paging);
        registration_.set_window_moved_hook(
            [&](FlagMap& map, const std::optional<VoxelKey>& previous) { pager->on_window_moved(map, previous); });
      }
      std::int64_t map_index = first_map_index_;
      bool finished = true;
      while (auto item = batches.pop()) {
        const SensorBatch& batch = item->batch;
        BatchReport report;
        report.index = batch.index;
        report.stamp_ns = batch.stamp_ns;
        report.read_ms = item->read_ms;
        report.batches_dropped = batches.dropped();
        const BatchRegistration r = registration_.process(batch);
        report.points_sensed = r.points_sensed;
        report.packets = batch.packets;
        report.points_without_pose = r.points_without_pose;
        report.points_rejected = r.points_rejected;
        report.rejected = r.rejected;
        report.counters = r.counters;
        report.registration_ms = r.elapsed_ms;
        report.terrain = terrain_.add(batch, r, registration_.trajectory(), &diagnostics_);
        if (config_.deltas) report.delta = make_delta(batch, r, terrain_);
        std::optional<StoreBatch> stored;
        if (pager) {
          stored.emplace();
          stored->index = map_index++;
          stored->stamp_ns = batch.stamp_ns;
          stored->T_world_lidar = r.T_world_lidar;
          if (!anchor_stored_ && registration_.world()) {
            stored->anchor = registration_.world()->anchor();
            anchor_stored_ = true;
          }
          std::optional<Eigen::Vector2d> robot;
          if (r.T_world_lidar) robot = r.T_world_lidar->translation().head<2>();
          pager->after_batch(registration_.flag_map(), robot, stored->index, batch.stamp_ns, *stored);
          report.store.map_index = stored->index;
          report.store.paging = pager->stats();
        }
        bool pushed = false;
        if (texturing) {
          pushed = texture_work.push({std::move(report), terrain_.take_texture_jobs(), std::move(stored)});
        } else {
          pushed = to_store_or_reports(std::move(report), std::move(stored));
        }
        if (!pushed) {
          finished = false;
          break;
        }
      }
      if (pager && finished) {  // also after stop(): what changed since the last writes is kept
        StoreBatch flush;
        flush.is_batch = false;
        flush.index = map_index;
        pager->finish(flush);
        if (texturing) {
          texture_work.push({std::nullopt, {}, std::move(flush)});
        } else {
          to_store_or_reports(std::nullopt, std::move(flush));
        }
      }
    } catch (...) {
      fail();
    }
    registration_.set_window_moved_hook({});
    if (texturing) {
      texture_work.close();
    } else if (storing) {
      store_work.close();
    } else {
      reports.close();
    }
  });

  std::thread texture_thread;
  if (texturing) {
    texture_thread = std::thread([&] {
      try {
        const std::unique_ptr<TexturePainter> painter = config_.make_painter();
        painter_name = painter->name();
        std::optional<TexturePager> pager;
        if (storing) {
          pager.emplace(tdb_, std::make_unique<MapStore>(config_.store->path, MapOpen::kRead), committed_, failed_,
                        texture_bytes_queued, paging);
        }
        while (auto work = texture_work.pop()) {
          if (!work->report) {  // the final flush
            if (pager && work->store) pager->finish(*work->store);
            if (!to_store_or_reports(std::nullopt, std::move(work->store))) break;
            continue;
          }
          TextureBatchStats& stats = work->report->texture;
          const auto t0 = Clock::now();
          for (const TextureJob& job : work->jobs) {
            const std::size_t before = tdb_.size();
            NodeTexture& texture = pager ? pager->texture(job.key) : tdb_.get_or_create(job.key);
            stats.textures_created += tdb_.size() - before;
            const std::size_t painted = painter->paint(job, texture.texels);
            if (painted > 0) {
              ++texture.revision;
              texture.updated_ns = job.images ? job.images->stamp_ns : 0;
              if (work->report->delta) add_texture(*work->report, texture);
            }
            stats.texels_painted += painted;
            ++stats.jobs;
          }
          stats.paint_ms = ms_between(t0, Clock::now());
          stats.tdb_textures = tdb_.size();
          if (pager && work->store) {
            StoreBatch& b = *work->store;
            const Eigen::Vector2d robot = b.T_world_lidar ? Eigen::Vector2d(b.T_world_lidar->translation().head<2>())
                                                          : Eigen::Vector2d(std::nan(""), std::nan(""));
            if (b.T_world_lidar) pager->after_batch(robot, b.index, b.stamp_ns, b);
            work->report->store.paging.resident_textures = tdb_.size();
            work->report->store.paging.textures_loaded = pager->loaded();
            work->report->store.paging.textures_evicted = pager->evicted();
            work->report->store.paging.textures_deferred = pager->deferred();
            work->report->store.paging.texture_bytes_queued = texture_bytes_queued.load();
          }
          if (!to_store_or_reports(std::move(work->report), std::move(work->store))) break;
        }
      } catch (...) {
        fail();
      }
      if (storing) {
        store_work.close();
      } else {
        reports.close();
      }
    });
  }

  std::thread store_thread;
  if (storing) {
    store_thread = std::thread([&] {
      try {
        while (auto work = store_work.pop()) {
          const std::size_t depth = store_work.size();
          const auto t0 = Clock::now();
          const StoreWriteTimes parts = writer_->write(work->batch);
          const std::size_t textures = work->batch.textures.size();
          std::size_t texture_bytes = 0;
          for (const StoreBatch::Texture& t : work->batch.textures) texture_bytes += t.texels->size() * sizeof(std::uint32_t);
          texture_bytes_queued -= texture_bytes;
          if (work->batch.is_batch) committed_.store(work->batch.index);
          if (!work->report) continue;
          StoreBatchStats& stats = work->report->store;
          stats.durable = true;
          stats.write_ms = ms_between(t0, Clock::now());
          stats.queue_depth = depth;
          stats.parts = parts;
          stats.voxels = work->batch.voxels.size();
          stats.node_colors = work->batch.node_colors.size();
          stats.textures = textures;
          if (!reports.push(std::move(*work->report))) break;
        }
      } catch (...) {
        fail();
      }
      reports.close();
    });
  }

  PipelineTotals totals;
  std::optional<std::int64_t> released_at;
  while (auto report = reports.pop()) {
    ++totals.batches;
    if (config_.release_period_ns > 0 && (!released_at || report->stamp_ns - *released_at >= config_.release_period_ns)) {
      if (released_at) {
        release_free_heap();
        ++totals.heap_releases;
      }
      released_at = report->stamp_ns;
    }
    totals.batches_rejected += report->rejected ? 1U : 0U;
    if (on_batch) {
      try {
        on_batch(*report);
      } catch (...) {
        fail();
        reports.close();
      }
    }
  }
  source_thread.join();
  terrain_thread.join();
  if (texture_thread.joinable()) texture_thread.join();
  if (store_thread.joinable()) store_thread.join();
  // The stages' buffers, freed as they stopped, go back to the kernel now rather than at the
  // next period (a soak's last RSS sample, taken here, had ~110 MB of freed heap still resident).
  if (config_.release_period_ns > 0) release_free_heap();
  totals.texture_queue_high_water = texture_work.high_water();
  totals.store_queue_high_water = store_work.high_water();
  totals.store_queue_waits = store_work.waits();
  totals.painter = painter_name;
  totals.batches_dropped = batches.dropped();
  totals.queue_high_water = batches.high_water();
  totals.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  error.rethrow();
  return totals;
}

}  // namespace terrascope
