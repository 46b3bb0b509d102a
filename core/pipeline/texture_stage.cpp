#include "core/pipeline/texture_stage.hpp"

#include <chrono>
#include <cmath>
#include <utility>

namespace terrascope {
namespace {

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

void TextureStage::paint(StageWork& work, TexturePainter& painter, TexturePager* pager) {
  using Clock = std::chrono::steady_clock;
  BatchReport& report = *work.report;
  TextureBatchStats& stats = report.texture;
  const auto t0 = Clock::now();
  for (const TextureJob& job : work.jobs) {
    const std::size_t before = tdb_.size();
    NodeTexture& texture = pager != nullptr ? pager->texture(job.key) : tdb_.get_or_create(job.key);
    stats.textures_created += tdb_.size() - before;
    const std::size_t painted = painter.paint(job, texture.texels);
    if (painted > 0) {
      ++texture.revision;
      texture.updated_ns = job.images ? job.images->stamp_ns : 0;
      if (report.delta) add_texture(report, texture);
    }
    stats.texels_painted += painted;
    ++stats.jobs;
  }
  stats.paint_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  stats.tdb_textures = tdb_.size();
  std::vector<TextureJob>().swap(work.jobs);  // their images are no longer needed downstream
  if (pager != nullptr && work.store) {
    StoreBatch& b = *work.store;
    const Eigen::Vector2d robot = b.T_world_lidar ? Eigen::Vector2d(b.T_world_lidar->translation().head<2>())
                                                  : Eigen::Vector2d(std::nan(""), std::nan(""));
    if (b.T_world_lidar) pager->after_batch(robot, b.index, b.stamp_ns, b);
    PagingStats& paging = report.store.paging;
    paging.resident_textures = tdb_.size();
    paging.textures_loaded = pager->loaded();
    paging.textures_evicted = pager->evicted();
    paging.textures_deferred = pager->deferred();
    paging.texture_bytes_queued = shared_.texture_bytes_queued.load();
  }
}

void TextureStage::run(WorkQueue& in, WorkQueue& out) {
  struct Done {
    WorkQueue& out;
    ~Done() { out.close(); }
  } done{out};
  const std::unique_ptr<TexturePainter> painter = config_.make_painter();
  painter_name_ = painter->name();
  std::optional<TexturePager> pager;
  if (config_.store_path) {
    pager.emplace(tdb_, std::make_unique<MapStore>(*config_.store_path, MapOpen::kRead), shared_.committed,
                  shared_.failed, shared_.texture_bytes_queued, config_.paging);
  }
  while (auto work = in.pop()) {
    if (work->report) {
      paint(*work, *painter, pager ? &*pager : nullptr);
    } else if (pager && work->store) {  // the final flush
      pager->finish(*work->store);
    }
    if (!out.push(std::move(*work))) return;
  }
}

}  // namespace terrascope
