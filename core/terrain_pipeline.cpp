#include "core/terrain_pipeline.hpp"

#include <chrono>
#include <mutex>
#include <optional>
#include <thread>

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
  BatchReport report;
  std::vector<TextureJob> jobs;
};

TerrainConfig terrain_config(const PipelineConfig& config) {
  TerrainConfig terrain = config.terrain;
  terrain.texture_jobs = terrain.texture_jobs && static_cast<bool>(config.make_painter);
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

}  // namespace

TerrainPipeline::TerrainPipeline(BatchSource& source, PipelineConfig config)
    : source_(source), config_(config), registration_(config.registration), terrain_(terrain_config(config)) {}

PipelineTotals TerrainPipeline::run(const std::function<void(const BatchReport&)>& on_batch) {
  const auto t_start = Clock::now();
  const OverflowPolicy policy =
      config_.mode == SourceMode::kLive ? OverflowPolicy::kDropOldest : OverflowPolicy::kBlock;
  BoundedQueue<ReadBatch> batches(config_.queue_capacity, policy);
  BoundedQueue<BatchReport> reports(64);  // small records; lossless
  const bool texturing = static_cast<bool>(config_.make_painter);
  BoundedQueue<TextureWork> texture_work(config_.texture_queue_capacity);  // lossless: jobs are small
  std::string painter_name;
  FirstError error;
  // A stage failed: keep its error, stop the source and unblock every queue.
  auto fail = [&] {
    error.capture();
    stop_.store(true);
    batches.close();
    texture_work.close();
  };
  std::size_t count = source_.size();
  if (config_.max_batches > 0) count = std::min(count, config_.max_batches);

  std::thread source_thread([&] {
    try {
      for (std::size_t i = 0; i < count && !stop_.load(); ++i) {
        const auto t0 = Clock::now();
        ReadBatch item{source_.read(i), 0.0};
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
      while (auto item = batches.pop()) {
        const SensorBatch& batch = item->batch;
        BatchReport report;
        report.index = batch.index;
        report.stamp_ns = batch.stamp_ns;
        report.read_ms = item->read_ms;
        const BatchRegistration r = registration_.process(batch);
        report.points_sensed = r.points_sensed;
        report.points_without_pose = r.points_without_pose;
        report.points_rejected = r.points_rejected;
        report.rejected = r.rejected;
        report.counters = r.counters;
        report.registration_ms = r.elapsed_ms;
        report.terrain = terrain_.add(batch, r, registration_.trajectory(), &diagnostics_);
        if (texturing) {
          if (!texture_work.push({std::move(report), terrain_.take_texture_jobs()})) break;
        } else if (!reports.push(std::move(report))) {
          break;
        }
      }
    } catch (...) {
      fail();
    }
    if (texturing) {
      texture_work.close();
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
        while (auto work = texture_work.pop()) {
          TextureBatchStats& stats = work->report.texture;
          const auto t0 = Clock::now();
          for (const TextureJob& job : work->jobs) {
            const std::size_t before = tdb_.size();
            NodeTexture& texture = tdb_.get_or_create(job.key);
            stats.textures_created += tdb_.size() - before;
            const std::size_t painted = painter->paint(job, texture.texels);
            if (painted > 0) {
              ++texture.revision;
              texture.updated_ns = job.images ? job.images->stamp_ns : 0;
            }
            stats.texels_painted += painted;
            ++stats.jobs;
          }
          stats.paint_ms = ms_between(t0, Clock::now());
          stats.tdb_textures = tdb_.size();
          if (!reports.push(std::move(work->report))) break;
        }
      } catch (...) {
        fail();
      }
      reports.close();
    });
  }

  PipelineTotals totals;
  while (auto report = reports.pop()) {
    ++totals.batches;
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
  totals.texture_queue_high_water = texture_work.high_water();
  totals.painter = painter_name;
  totals.batches_dropped = batches.dropped();
  totals.queue_high_water = batches.high_water();
  totals.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  error.rethrow();
  return totals;
}

}  // namespace terrascope
