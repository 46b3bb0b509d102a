#pragma once
// One open log or map in the operator application (docs/architecture.md §7–8). A log plays through
// the same TerrainPipeline as `terrascope-cli build`, writing a map file as it goes; a map file
// opens for viewing only. Nothing here blocks the UI thread:
//   - the pipeline thread opens the source (indexing a long log), runs the pipeline and paces
//     its reports with a PlaybackPacer; each report's TerrainDelta is staged for the UI;
//   - the query thread answers timeline scrubbing: the terrain as it was at t (terrain_at on
//     the map file), the trajectory up to t, and the log's images and navigation of t (from a
//     second copy of the source, so that it never races the pipeline's reads).
// Results are staged under a mutex and announced with one queued signal; the UI takes them.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <QObject>
#include <QString>

#include "core/sensors/batch_source.hpp"
#include "core/pipeline/playback_pacer.hpp"
#include "core/store/terrain_at_time.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
#include "gpu/texture_backend.hpp"

namespace terrascope::ui {

// Makes a log's source on a session thread; `progress` (fraction 0–1) reports a long index.
using SourceProgress = std::function<void(double)>;
using SourceFactory = std::function<std::unique_ptr<BatchSource>(const SourceProgress& progress)>;

struct SessionOptions {
  gpu::TextureBackend texture = gpu::TextureBackend::kAuto;
  bool autoplay = true;
  double speed = 1.0;
  // A live source (the robot link): no pacing (batches come as they are received), the pipeline
  // in live mode (drops the oldest batch when it lags), opened() once the first batch is in.
  bool live = false;
  // The playback clock (monotonic nanoseconds); the steady clock unless a test sets one.
  PlaybackPacer::Clock clock = &PlaybackPacer::steady_now_ns;
};

// A batch the pipeline finished, for the view, the docks and the plots.
struct LiveUpdate {
  BatchReport report;  // report.delta holds what changed
  // Live, when the view fell behind: the reports of earlier batches whose deltas were folded
  // into this one (merge_delta), for the statistics.
  std::vector<BatchReport> folded;
  std::size_t voxels_total = 0;  // registered so far (ground and nonground), as the CLI counts
};

// The terrain, cameras and telemetry of a past time.
struct PastView {
  std::int64_t at_ns = 0;
  std::shared_ptr<const TerrainState> state;
  std::vector<Eigen::Vector3d> trajectory;  // batch positions up to t
  std::vector<CameraImage> images;          // the log's images of t (none for a map alone)
  std::vector<NavSample> nav;
  std::optional<std::size_t> batch;  // the log's batch of t
  std::int64_t map_batch = -1;       // the map's batch of t (the state is the one right after it)
  std::size_t voxels_total = 0;      // ground + nonground first seen by t
};

struct SessionInfo {
  QString name;
  bool view_only = false;  // a map file opened alone
  bool live = false;       // the robot link: end_ns is processed_ns(), growing
  bool has_images = true;
  std::int64_t begin_ns = 0, end_ns = 0;
  std::size_t batches = 0;
  std::shared_ptr<const RigCalibration> rig;
};

class PlaybackSession : public QObject {
  Q_OBJECT

 public:
  // A log: `open_source` makes the pipeline's source, `open_second` the query thread's copy
  // (both on their own threads). The map is written to `map_path` (replaced if present).
  PlaybackSession(SourceFactory open_source, SourceFactory open_second, std::filesystem::path map_path,
                  SessionOptions options, QObject* parent = nullptr);
  // A map file, for viewing only.
  PlaybackSession(std::filesystem::path map_file, QObject* parent = nullptr);
  ~PlaybackSession() override;

  void start();
  void play();
  void pause();
  void set_speed(double speed);
  void step();
  // Shows the terrain of t: a past t from the map; a t not yet processed plays there as fast
  // as possible and pauses. `live` returns to the newest batch.
  void seek(std::int64_t t_ns);
  void go_live();

  bool playing() const { return pacer_.playing(); }
  double speed() const { return pacer_.speed(); }
  std::optional<PlaybackPace> pace() const { return pacer_.pace(); }  // while playing a log
  // A copy: the pipeline (or query) thread publishes it when the log opens and, live, at the
  // first batch, while the window's timers read it.
  SessionInfo info() const;
  std::int64_t processed_ns() const { return processed_ns_.load(); }  // the newest batch shown live
  bool viewing_past() const { return viewing_past_; }
  bool finished() const { return finished_.load(); }
  const std::filesystem::path& map_path() const { return map_path_; }
  PipelineTotals totals() const;

  std::vector<LiveUpdate> take_live();
  std::optional<PastView> take_past();

 signals:
  void opened();                // info() is valid
  void failed(const QString& message);
  void updates_ready();         // take_live() / take_past() have something
  void playback_finished();     // the pipeline reached the end of the log
  void progress(double fraction);  // while running ahead to a seek target
  void indexing(double fraction);  // while the log is opened and indexed

 private:
  void run_pipeline();
  void run_queries();
  PastView query(MapStore& store, BatchSource* second, std::int64_t at_ns);
  void announce();
  void publish(const SessionInfo& info);

  SourceFactory open_source_, open_second_;
  std::filesystem::path map_path_;
  SessionOptions options_;
  bool view_only_ = false;
  mutable std::mutex info_mutex_;  // guards info_
  SessionInfo info_;
  PlaybackPacer pacer_;
  std::unique_ptr<BatchSource> source_;
  std::unique_ptr<TerrainPipeline> pipeline_;
  PipelineTotals totals_;

  mutable std::mutex mutex_;  // guards the staged results, the query request and totals_
  std::vector<LiveUpdate> live_;
  std::optional<PastView> past_;
  std::optional<std::int64_t> query_at_;
  std::condition_variable query_wanted_;
  bool quitting_ = false;
  std::atomic<bool> announced_{false};

  std::atomic<std::int64_t> processed_ns_{INT64_MIN};
  std::atomic<std::int64_t> seek_target_ns_{INT64_MIN};
  std::atomic<bool> finished_{false};
  std::atomic<bool> quitting_live_{false};
  std::atomic<BatchSource*> source_raw_{nullptr};
  std::atomic<bool> durable_any_{false};
  std::size_t voxels_total_ = 0;  // the pipeline thread's running count
  bool viewing_past_ = false;     // UI thread
  std::thread pipeline_thread_, query_thread_;
};

}  // namespace terrascope::ui
