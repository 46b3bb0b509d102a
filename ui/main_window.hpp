#pragma once
// The operator's main window (docs/architecture.md §7): the terrain view in the centre; camera,
// telemetry and statistics docks; the transport bar (play/pause, step, speed, the timeline the
// operator drags backward and forward); menus, toolbar and a status bar with the mode, render
// rate, the pipeline's real-time factor, dropped batches and memory. Layout, recent files and
// settings persist through QSettings.

#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <thread>

#include <QElapsedTimer>
#include <QMainWindow>
#include <QStringList>

#include "core/pipeline/source_registry.hpp"
#include "ui/link_panel.hpp"
#include "ui/playback_session.hpp"
#include "ui/robot_connection.hpp"
#include "ui/terrain_scene.hpp"

class QAction;
class QActionGroup;
class QComboBox;
class QDockWidget;
class QLabel;
class QMenu;
class QProgressBar;
class QSlider;
class QTimer;

namespace terrascope::ui {

class VtkViewWidget;
class TelemetryPanel;
class CameraPanel;
class StatsPanel;

struct OpenOptions {
  gpu::TextureBackend texture = gpu::TextureBackend::kAuto;
  double speed = 1.0;
  bool autoplay = true;
};

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  // Each returns false (after a message box, unless `quiet`) when the input cannot be opened;
  // what was open stays open then.
  bool open_log(const QString& path, const OpenOptions& options = {});
  bool open_map(const QString& path, double speed = 1.0);  // the speed its playback starts at
  void open_simulator(double seconds, const OpenOptions& options = {});
  // Live teleoperation: connects to the robot (or starts the simulated one on loopback: the
  // embedded default) and maps what it sends; false (after a message) when it cannot.
  bool connect_robot(const RobotConnectionOptions& options);
  RobotConnection* connection() const { return connection_.get(); }
  LinkPanel* link_panel() const { return link_panel_; }

  PlaybackSession* session() const { return session_.get(); }
  TerrainScene* scene() const { return scene_.get(); }
  VtkViewWidget* view() const { return view_; }
  TelemetryPanel* telemetry() const { return telemetry_; }
  CameraPanel* cameras() const { return cameras_; }
  StatsPanel* stats() const { return stats_; }
  std::size_t shown_voxels() const { return shown_voxels_; }     // the count the view shows
  std::optional<std::int64_t> shown_batch() const { return shown_batch_; }  // the map batch shown
  std::int64_t shown_time_ns() const { return shown_time_ns_; }
  bool quiet_errors = false;  // tests and scripted runs: errors go to stderr, not message boxes
  QString last_error() const { return last_error_; }
  double shown_speed() const;  // the playback factor the speed box shows
  // The status bar's word that playback cannot keep the speed asked for; empty while it can.
  QString shown_pace_warning() const;
  // What the open session plays, as core/pipeline/source_registry.hpp named it (none: the
  // simulator or the robot link).
  std::optional<InputKind> input_kind() const { return input_kind_; }
  void seek_seconds(double t_s);  // into the log
  void set_measuring(bool on);     // Tools > Measure distance
  // Play / pause (Space). From a scrubbed past time (or in a map file) playback goes on from
  // there through the map, at the chosen speed, until it reaches the newest batch.
  void set_playing(bool playing);
  bool playing() const;
  void set_speed(double speed);  // the nearest of 0.25, 0.5, 1, 2, 4, 8
  // The clock that playback through the map runs on (ms, any origin): the wall clock unless set.
  // Each step asks for the view at the time this clock says, so a test that steps it sees the
  // same views however long each query of the map takes.
  std::function<std::int64_t()> playback_clock_ms;
  // The clock the sessions opened from now on pace a log by (monotonic ns): the steady clock
  // unless set, so that a test can show what a machine too slow for the speed would show.
  std::function<std::int64_t()> session_clock_ns;
  // The last measurement: second point − first (world ENU metres), once two points are picked.
  std::optional<Eigen::Vector3d> measured() const;
  // Writes the exports of what the view shows (voxels.ply, ground.glb, ground.obj, …) from the
  // map file into `dir`, on a worker thread; export_finished() reports the outcome.
  void export_to(const QString& dir);

 signals:
  void session_opened();
  void playback_finished();
  void past_shown();
  void error_reported(const QString& message);
  void export_finished(const QString& error, const QString& summary);  // error empty on success

 protected:
  void closeEvent(QCloseEvent* e) override;
  void keyPressEvent(QKeyEvent* e) override;
  bool eventFilter(QObject* watched, QEvent* e) override;  // drive keys, wherever the focus is
  void changeEvent(QEvent* e) override;  // losing the keyboard releases the drive keys

 private:
  void build_menus();
  void build_transport();
  void build_docks();
  // `kind`: what the source registry said the opened path is (none for the simulator and live).
  void adopt(std::unique_ptr<PlaybackSession> session, const QString& mode, const QString& recent,
             std::optional<InputKind> kind = std::nullopt);
  void on_opened();
  void on_updates();
  void on_finished();
  void on_failed(const QString& message);
  void show_past(const PastView& view);
  void apply_live(const LiveUpdate& u);
  void update_transport();
  void update_status();
  void update_pace();
  void start_past_playback();
  void stop_past_playback();
  void past_tick();
  void report_error(const QString& title, const QString& message);
  void add_recent(const QString& path);
  void rebuild_recent_menu();
  void open_dialog_log();
  void open_dialog_map();
  void connect_dialog();
  void end_live();
  void request_render();  // a redraw for new data, coalesced
  void export_map();
  void toggle_measure(bool on);
  void measure_click(int x, int y);
  std::filesystem::path session_map_path(const QString& name) const;

 public:
  // Where the session maps are (the cache's sessions/ folder; ui/session_maps.hpp).
  static std::filesystem::path sessions_folder();

 private:

  VtkViewWidget* view_ = nullptr;
  std::unique_ptr<TerrainScene> scene_;
  std::unique_ptr<PlaybackSession> session_;
  TelemetryPanel* telemetry_ = nullptr;
  CameraPanel* cameras_ = nullptr;
  StatsPanel* stats_ = nullptr;
  LinkPanel* link_panel_ = nullptr;
  QDockWidget* link_dock_ = nullptr;
  std::unique_ptr<RobotConnection> connection_;  // a live session's link (after session_ in destruction)
  QAction* play_ = nullptr;
  QAction* step_ = nullptr;
  QAction* live_ = nullptr;
  QAction* measure_ = nullptr;
  QComboBox* speed_ = nullptr;
  QSlider* timeline_ = nullptr;
  QLabel* time_label_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* mode_label_ = nullptr;
  QLabel* fps_label_ = nullptr;
  QLabel* rtf_label_ = nullptr;
  QLabel* pace_label_ = nullptr;  // shown while playback cannot keep the speed asked for
  bool pace_reported_ = false;    // this session's shortfall was said on standard error
  QLabel* dropped_label_ = nullptr;
  QLabel* memory_label_ = nullptr;
  QLabel* measure_label_ = nullptr;
  QMenu* recent_menu_ = nullptr;
  QTimer* status_timer_ = nullptr;
  QTimer* render_timer_ = nullptr;
  QElapsedTimer since_render_;
  double last_render_ms_ = 0.0;
  std::size_t live_dropped_ = 0;  // batches the live pipeline dropped so far
  QString last_error_;
  QString mode_;
  std::optional<InputKind> input_kind_;
  bool slider_dragging_ = false;
  bool rebasing_ = false;  // returning from the past: live deltas wait for the newest state
  std::vector<LiveUpdate> held_;  // …here
  std::size_t shown_voxels_ = 0;
  std::optional<std::int64_t> shown_batch_;
  std::int64_t shown_time_ns_ = 0;
  std::size_t rejected_ = 0;
  QTimer* past_timer_ = nullptr;  // playback through the map from a past time
  bool past_playing_ = false;
  bool query_pending_ = false;     // a past view is on its way
  std::int64_t past_from_ns_ = 0;
  QElapsedTimer past_clock_;
  std::int64_t past_clock_start_ms_ = 0;  // playback_clock_ms() when playback began
  std::deque<std::int64_t> recent_batches_ms_;  // wall times of the last live batches (rate)
  QElapsedTimer wall_;
  double render_ms_sum_ = 0.0;
  std::size_t render_frames_ = 0;
  std::vector<Eigen::Vector3d> measure_points_;
  std::optional<std::pair<std::int64_t, Eigen::Vector3d>> last_pose_;  // the last live batch's, for the track speed
  std::filesystem::path temp_map_;  // a log's session map, removed on close
  std::thread export_thread_;
};

}  // namespace terrascope::ui
