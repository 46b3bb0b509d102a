#include "ui/playback_session.hpp"

#include <algorithm>
#include <cstdio>

#include <QMetaObject>

#include "core/store/map_grid.hpp"
#include "core/store/map_store.hpp"
#include "gpu/texture_backend.hpp"

namespace terrascope::ui {
namespace {

constexpr std::size_t kMaxStagedUpdates = 8;  // the pipeline waits (losslessly) beyond this


// The log's batch of t: the last one stamped ≤ t (the first for t before the log).
std::size_t batch_of(const BatchSource& source, std::int64_t t_ns) {
  std::size_t lo = 0, hi = source.size();
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (source.stamp_ns(mid) <= t_ns) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

}  // namespace

PlaybackSession::PlaybackSession(SourceFactory open_source, SourceFactory open_second, std::filesystem::path map_path,
                                 SessionOptions options, QObject* parent)
    : QObject(parent),
      open_source_(std::move(open_source)),
      open_second_(std::move(open_second)),
      map_path_(std::move(map_path)),
      options_(std::move(options)),
      pacer_(options_.clock ? options_.clock : PlaybackPacer::Clock(&PlaybackPacer::steady_now_ns)) {
  // Set here, not on the pipeline thread: the window reads the speed as the session opens.
  pacer_.set_speed(options_.speed);
}

PlaybackSession::PlaybackSession(std::filesystem::path map_file, QObject* parent)
    : QObject(parent), map_path_(std::move(map_file)), view_only_(true) {}

PlaybackSession::~PlaybackSession() {
  {
    const std::lock_guard lock(mutex_);
    quitting_ = true;
  }
  query_wanted_.notify_all();
  pacer_.stop();  // the pipeline's next report stops it
  quitting_live_.store(true);
  if (BatchSource* s = source_raw_.load()) s->interrupt();  // a live source waiting for the link
  if (pipeline_thread_.joinable()) pipeline_thread_.join();
  if (query_thread_.joinable()) query_thread_.join();
}

void PlaybackSession::start() {
  if (!view_only_) pipeline_thread_ = std::thread([this] { run_pipeline(); });
  query_thread_ = std::thread([this] { run_queries(); });
}

void PlaybackSession::play() {
  if (viewing_past_ && !view_only_) go_live();
  pacer_.play();
}

void PlaybackSession::pause() { pacer_.pause(); }
void PlaybackSession::set_speed(double speed) { pacer_.set_speed(speed); }

void PlaybackSession::step() {
  if (viewing_past_ && !view_only_) go_live();
  pacer_.pause();
  pacer_.step();
}

void PlaybackSession::seek(std::int64_t t_ns) {
  if (!view_only_ && t_ns > processed_ns_.load()) {
    // Not processed yet: run there as fast as possible, then pause. The view follows live.
    viewing_past_ = false;
    seek_target_ns_.store(t_ns);
    pacer_.run_until(t_ns);
    return;
  }
  pacer_.pause();
  viewing_past_ = true;
  {
    const std::lock_guard lock(mutex_);
    query_at_ = t_ns;  // the newest request wins
  }
  query_wanted_.notify_all();
}

void PlaybackSession::go_live() {
  // The view must show the newest state again before the next deltas apply on top of it.
  seek(processed_ns_.load());
  viewing_past_ = false;
}

PipelineTotals PlaybackSession::totals() const {
  const std::lock_guard lock(mutex_);
  return totals_;
}

std::vector<LiveUpdate> PlaybackSession::take_live() {
  std::vector<LiveUpdate> out;
  {
    const std::lock_guard lock(mutex_);
    out.swap(live_);
    announced_.store(false);
  }
  query_wanted_.notify_all();  // also wakes a pipeline thread waiting for room
  return out;
}

std::optional<PastView> PlaybackSession::take_past() {
  const std::lock_guard lock(mutex_);
  announced_.store(false);
  return std::exchange(past_, std::nullopt);
}

void PlaybackSession::announce() {
  if (!announced_.exchange(true)) {
    QMetaObject::invokeMethod(this, [this] { emit updates_ready(); }, Qt::QueuedConnection);
  }
}

SessionInfo PlaybackSession::info() const {
  const std::lock_guard lock(info_mutex_);
  return info_;
}

void PlaybackSession::publish(const SessionInfo& info) {
  const std::lock_guard lock(info_mutex_);
  info_ = info;
}

void PlaybackSession::run_pipeline() {
  try {
    double reported = -1.0;
    source_ = open_source_([this, &reported](double f) {
      if (f - reported < 0.01 && f < 1.0) return;
      reported = f;
      QMetaObject::invokeMethod(this, [this, f] { emit indexing(f); }, Qt::QueuedConnection);
    });
    source_raw_.store(source_.get());
    if (quitting_live_.load()) source_->interrupt();
    SessionInfo info;  // this thread's; published for the window
    info.name = QString::fromStdString(source_->name());
    info.live = options_.live;
    info.batches = source_->size();
    if (info.batches == 0 && !info.live) throw Error(source_->name() + ": the log has no batches");
    if (!info.live) {
      info.begin_ns = source_->stamp_ns(0);
      info.end_ns = source_->stamp_ns(info.batches - 1);
    }
    info.rig = source_->rig();
    info.has_images = info.rig && !info.rig->cameras.empty();
    publish(info);
    if (!info.live) QMetaObject::invokeMethod(this, [this] { emit opened(); }, Qt::QueuedConnection);

    PipelineConfig config;
    config.deltas = true;
    config.mode = info.live ? SourceMode::kLive : SourceMode::kLog;
    const bool painting = options_.texture != gpu::TextureBackend::kOff;
    config.terrain.color = painting || info.has_images;
    if (painting && info.has_images) {
      config.make_painter = gpu::texture_painter_factory(
          options_.texture, [](const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); });
    }
    remove_map_files(map_path_);
    StoreConfig store;
    store.path = map_path_;
    store.source_name = source_->name();
    config.store = store;
    pipeline_ = std::make_unique<TerrainPipeline>(*source_, config);
    if (options_.autoplay) pacer_.play();

    const PipelineTotals totals = pipeline_->run([this, &info](const BatchReport& r) {
      if (info.live) {
        if (quitting_live_.load()) {
          pipeline_->stop();
          return;
        }
        if (processed_ns_.load() == INT64_MIN) {  // the first batch: now the session has a start
          info.begin_ns = info.end_ns = r.stamp_ns;
          publish(info);
          QMetaObject::invokeMethod(this, [this] { emit opened(); }, Qt::QueuedConnection);
        }
      } else if (!pacer_.wait_until_due(r.stamp_ns)) {
        pipeline_->stop();
        return;
      }
      voxels_total_ += r.registration.counters.new_voxels;
      durable_any_.store(true);
      processed_ns_.store(r.stamp_ns);
      {
        std::unique_lock lock(mutex_);
        if (info.live && live_.size() >= kMaxStagedUpdates && live_.back().report.delta && r.delta) {
          // A robot does not wait for the view: fold this batch into the newest staged one.
          LiveUpdate& last = live_.back();
          BatchReport earlier = last.report;
          earlier.delta.reset();
          last.folded.push_back(std::move(earlier));
          auto merged = std::make_shared<TerrainDelta>(std::move(*last.report.delta));
          merge_delta(*merged, TerrainDelta(*r.delta));
          last.report = r;
          last.report.delta = std::move(merged);
          last.voxels_total = voxels_total_;
        } else {
          query_wanted_.wait(lock, [this] { return quitting_ || live_.size() < kMaxStagedUpdates; });
          live_.push_back({r, {}, voxels_total_});
        }
      }
      const std::int64_t target = seek_target_ns_.load();
      if (target > INT64_MIN && info.end_ns > info.begin_ns) {
        const double f = static_cast<double>(r.stamp_ns - info.begin_ns) /
                         static_cast<double>(std::max<std::int64_t>(1, target - info.begin_ns));
        QMetaObject::invokeMethod(this, [this, f] { emit progress(std::min(1.0, f)); }, Qt::QueuedConnection);
        if (r.stamp_ns >= target) seek_target_ns_.store(INT64_MIN);
      }
      announce();
    });
    {
      const std::lock_guard lock(mutex_);
      totals_ = totals;
    }
    finished_.store(true);
    if (!pacer_.stopped()) QMetaObject::invokeMethod(this, [this] { emit playback_finished(); }, Qt::QueuedConnection);
  } catch (const std::exception& e) {
    const QString message = QString::fromStdString(e.what());
    finished_.store(true);
    QMetaObject::invokeMethod(this, [this, message] { emit failed(message); }, Qt::QueuedConnection);
  } catch (...) {
    finished_.store(true);
    QMetaObject::invokeMethod(
        this, [this] { emit failed(tr("internal error: an exception of unknown type in the pipeline")); },
        Qt::QueuedConnection);
  }
}

void PlaybackSession::run_queries() {
  std::unique_ptr<MapStore> store;
  std::unique_ptr<BatchSource> second;
  try {
    if (view_only_) {
      store = std::make_unique<MapStore>(map_path_, MapOpen::kView);
      const std::vector<BatchPose> trajectory = store->trajectory();
      if (trajectory.empty()) throw Error(map_path_.string() + ": the map has no batches");
      SessionInfo info;
      info.name = QString::fromStdString(map_path_.filename().string());
      info.view_only = true;
      info.has_images = false;
      info.batches = trajectory.size();
      info.begin_ns = trajectory.front().stamp_ns;
      info.end_ns = trajectory.back().stamp_ns;
      publish(info);
      processed_ns_.store(info.end_ns);
      finished_.store(true);
      QMetaObject::invokeMethod(this, [this] { emit opened(); }, Qt::QueuedConnection);
      {
        const std::lock_guard lock(mutex_);
        if (!query_at_) query_at_ = info.end_ns;  // open on the whole map
      }
    }
  } catch (const std::exception& e) {
    const QString message = QString::fromStdString(e.what());
    QMetaObject::invokeMethod(this, [this, message] { emit failed(message); }, Qt::QueuedConnection);
    return;
  } catch (...) {
    QMetaObject::invokeMethod(
        this, [this] { emit failed(tr("internal error: an exception of unknown type opening the map")); },
        Qt::QueuedConnection);
    return;
  }
  for (;;) {
    std::int64_t at_ns = 0;
    {
      std::unique_lock lock(mutex_);
      query_wanted_.wait(lock, [this] { return quitting_ || query_at_.has_value(); });
      if (quitting_) return;
      at_ns = *std::exchange(query_at_, std::nullopt);
    }
    try {
      if (!store) {
        if (!durable_any_.load()) continue;  // nothing is in the map yet
        store = std::make_unique<MapStore>(map_path_, MapOpen::kRead);
      }
      if (!second && open_second_) second = open_second_({});
      PastView view = query(*store, second.get(), at_ns);
      {
        const std::lock_guard lock(mutex_);
        past_ = std::move(view);
      }
      announce();
    } catch (const std::exception& e) {
      const QString message = QString::fromStdString(e.what());
      QMetaObject::invokeMethod(this, [this, message] { emit failed(message); }, Qt::QueuedConnection);
    } catch (...) {
      QMetaObject::invokeMethod(
          this, [this] { emit failed(tr("internal error: an exception of unknown type in a map query")); },
          Qt::QueuedConnection);
    }
  }
}

PastView PlaybackSession::query(MapStore& store, BatchSource* second, std::int64_t at_ns) {
  PastView view;
  view.at_ns = at_ns;
  const std::optional<BatchPose> batch = store.batch_at(at_ns);
  if (!batch) return view;
  const std::vector<NodeKey> keys = store.node_keys();
  auto state = std::make_shared<TerrainState>(terrain_after(store, keys, *batch, stored_mesh_config(store)));
  view.map_batch = batch->index;
  view.voxels_total = state->nonground.size() + state->ground_voxels;
  for (const BatchPose& p : store.trajectory()) {
    if (p.index > batch->index) break;
    if (p.T_world_lidar) view.trajectory.push_back(p.T_world_lidar->translation());
  }
  view.state = std::move(state);
  if (second != nullptr && second->size() > 0) {
    const std::size_t i = batch_of(*second, batch->stamp_ns);
    SensorBatch b = second->read(i);
    view.batch = i;
    view.images = std::move(b.images);
    view.nav = std::move(b.nav);
  }
  return view;
}

}  // namespace terrascope::ui
