#include "ui/main_window.hpp"
#include "ui/session_maps.hpp"

#include <unistd.h>

#include <cstdio>

#include <QAction>
#include <QCheckBox>
#include <QDialog>
#include <QDialogButtonBox>
#include <QFormLayout>
#include <QLineEdit>
#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QFileDialog>
#include <QFileInfo>
#include <QKeyEvent>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QProgressBar>
#include <QSettings>
#include <QSlider>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTimer>
#include <QToolBar>

#include <vtkCellPicker.h>
#include <vtkRenderer.h>

#include "core/link/live_source.hpp"
#include "core/store/map_store.hpp"
#include "core/pipeline/map_export.hpp"
#include "core/pipeline/source_registry.hpp"
#include "core/base/process_memory.hpp"
#include "sim/drives.hpp"
#include "sim/sim_source.hpp"
#include "ui/camera_panel.hpp"
#include "ui/stats_panel.hpp"
#include "ui/telemetry_panel.hpp"
#include "ui/vtk_view_widget.hpp"

namespace terrascope::ui {
namespace {

constexpr int kMaxRecent = 8;
const std::array<double, 6> kSpeeds = {0.25, 0.5, 1.0, 2.0, 4.0, 8.0};

double seconds_between(std::int64_t a_ns, std::int64_t b_ns) { return static_cast<double>(b_ns - a_ns) * 1e-9; }

std::size_t image_bytes(const std::vector<CameraImage>& images) {
  std::size_t bytes = 0;
  for (const CameraImage& i : images) bytes += i.bgr.total() * i.bgr.elemSize();
  return bytes;
}

}  // namespace

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  // What a killed run left in the cache goes now (ui/session_maps.hpp).
  remove_orphaned_session_maps(sessions_folder());
  setWindowTitle(QStringLiteral("Terrascope"));
  setObjectName(QStringLiteral("MainWindow"));
  resize(1280, 800);
  view_ = new VtkViewWidget(this);
  setCentralWidget(view_);
  scene_ = std::make_unique<TerrainScene>(view_->renderer());
  connect(view_, &VtkViewWidget::rendered, this, [this](double ms) {
    render_ms_sum_ += ms;
    ++render_frames_;
    last_render_ms_ = ms;
    since_render_.restart();
  });
  since_render_.start();
  render_timer_ = new QTimer(this);
  render_timer_->setSingleShot(true);
  connect(render_timer_, &QTimer::timeout, this, [this] { view_->update(); });
  connect(view_, &VtkViewWidget::clicked, this, &MainWindow::measure_click);

  build_docks();
  build_transport();
  build_menus();
  qApp->installEventFilter(this);

  mode_label_ = new QLabel(tr("No log open"), this);
  fps_label_ = new QLabel(this);
  rtf_label_ = new QLabel(this);
  pace_label_ = new QLabel(this);
  pace_label_->setStyleSheet(QStringLiteral("QLabel { color: #b35900; font-weight: bold; }"));
  pace_label_->hide();
  dropped_label_ = new QLabel(this);
  memory_label_ = new QLabel(this);
  measure_label_ = new QLabel(this);
  statusBar()->addWidget(mode_label_);
  statusBar()->addWidget(measure_label_);
  for (QLabel* l : {pace_label_, fps_label_, rtf_label_, dropped_label_, memory_label_}) statusBar()->addPermanentWidget(l);

  QSettings settings;
  restoreGeometry(settings.value(QStringLiteral("window/geometry")).toByteArray());
  restoreState(settings.value(QStringLiteral("window/state")).toByteArray());
  scene_->set_coloring(static_cast<GroundColoring>(settings.value(QStringLiteral("view/coloring"), 0).toInt()));
  scene_->set_camera_mode(static_cast<CameraMode>(settings.value(QStringLiteral("view/camera"), 1).toInt()));

  past_timer_ = new QTimer(this);
  past_timer_->setInterval(50);
  connect(past_timer_, &QTimer::timeout, this, &MainWindow::past_tick);
  status_timer_ = new QTimer(this);
  connect(status_timer_, &QTimer::timeout, this, &MainWindow::update_status);
  status_timer_->start(500);
  wall_.start();
  update_transport();
}

MainWindow::~MainWindow() {
  qApp->removeEventFilter(this);
  if (export_thread_.joinable()) export_thread_.join();
  session_.reset();  // joins its threads before the map file goes
  link_panel_->set_connection(nullptr);
  connection_.reset();
  if (!temp_map_.empty()) remove_map_files(temp_map_);
}

void MainWindow::build_docks() {
  auto dock = [this](const QString& title, const QString& name, QWidget* content, Qt::DockWidgetArea area) {
    auto* d = new QDockWidget(title, this);
    d->setObjectName(name);
    d->setWidget(content);
    addDockWidget(area, d);
    return d;
  };
  telemetry_ = new TelemetryPanel(this);
  cameras_ = new CameraPanel(this);
  stats_ = new StatsPanel(this);
  dock(tr("Telemetry"), QStringLiteral("telemetry"), telemetry_, Qt::RightDockWidgetArea);
  QDockWidget* camera_dock = dock(tr("Cameras"), QStringLiteral("cameras"), cameras_, Qt::BottomDockWidgetArea);
  QDockWidget* stats_dock = dock(tr("Statistics"), QStringLiteral("statistics"), stats_, Qt::BottomDockWidgetArea);
  link_panel_ = new LinkPanel(this);
  link_dock_ = dock(tr("Robot link"), QStringLiteral("robot_link"), link_panel_, Qt::RightDockWidgetArea);
  QDockWidget* telemetry_dock = findChild<QDockWidget*>(QStringLiteral("telemetry"));
  tabifyDockWidget(telemetry_dock, link_dock_);
  telemetry_dock->raise();  // a live session raises the link
  splitDockWidget(camera_dock, stats_dock, Qt::Horizontal);
  resizeDocks({camera_dock, stats_dock}, {640, 640}, Qt::Horizontal);
  resizeDocks({camera_dock}, {230}, Qt::Vertical);
}

void MainWindow::build_transport() {
  QToolBar* bar = addToolBar(tr("Transport"));
  bar->setObjectName(QStringLiteral("transport"));
  play_ = bar->addAction(tr("Play"));
  play_->setShortcut(Qt::Key_Space);
  play_->setToolTip(tr("Play / pause (Space)"));
  connect(play_, &QAction::triggered, this, [this] {
    if (session_) set_playing(!playing());
  });
  step_ = bar->addAction(tr("Step"));
  step_->setShortcut(Qt::Key_Period);
  step_->setToolTip(tr("One batch forward (.)"));
  connect(step_, &QAction::triggered, this, [this] {
    stop_past_playback();
    if (session_ && !session_->info().view_only) {
      if (session_->viewing_past()) {
        rebasing_ = true;
        held_.clear();
      }
      session_->step();
    }
    update_transport();
  });
  speed_ = new QComboBox(bar);
  for (const double s : kSpeeds) speed_->addItem(QStringLiteral("%1×").arg(s), s);
  speed_->setCurrentIndex(2);
  speed_->setToolTip(tr("Playback speed (+ / −)"));
  connect(speed_, &QComboBox::currentIndexChanged, this, [this](int i) {
    if (session_) session_->set_speed(speed_->itemData(i).toDouble());
  });
  bar->addWidget(speed_);
  timeline_ = new QSlider(Qt::Horizontal, bar);
  timeline_->setMinimumWidth(420);
  timeline_->setToolTip(tr("Drag to see the terrain, cameras and telemetry of any time"));
  connect(timeline_, &QSlider::sliderPressed, this, [this] { slider_dragging_ = true; });
  connect(timeline_, &QSlider::sliderMoved, this, [this](int ms) { seek_seconds(ms * 1e-3); });
  connect(timeline_, &QSlider::sliderReleased, this, [this] {
    slider_dragging_ = false;
    seek_seconds(timeline_->value() * 1e-3);
  });
  bar->addWidget(timeline_);
  time_label_ = new QLabel(bar);
  time_label_->setMinimumWidth(170);
  bar->addWidget(time_label_);
  live_ = bar->addAction(tr("Live"));
  live_->setShortcut(Qt::Key_End);
  live_->setToolTip(tr("Back to the newest processed batch (End)"));
  connect(live_, &QAction::triggered, this, [this] {
    stop_past_playback();
    if (session_ && session_->viewing_past() && !session_->info().view_only) {
      rebasing_ = true;
      held_.clear();
      session_->go_live();
    } else if (session_ && session_->info().view_only) {
      seek_seconds(seconds_between(session_->info().begin_ns, session_->info().end_ns));
    }
  });
  progress_ = new QProgressBar(bar);
  progress_->setMaximumWidth(120);
  progress_->setRange(0, 100);
  progress_->setFormat(tr("ahead %p%"));
  progress_->setVisible(false);
  bar->addWidget(progress_);
}

void MainWindow::build_menus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* open_log = file->addAction(tr("Open &log…"));
  open_log->setShortcut(QKeySequence::Open);
  connect(open_log, &QAction::triggered, this, &MainWindow::open_dialog_log);
  QAction* open_map = file->addAction(tr("Open &map…"));
  open_map->setShortcut(Qt::CTRL | Qt::Key_M);
  connect(open_map, &QAction::triggered, this, &MainWindow::open_dialog_map);
  QAction* sim = file->addAction(tr("&Simulated drive"));
  sim->setShortcut(Qt::CTRL | Qt::Key_N);
  connect(sim, &QAction::triggered, this, [this] { open_simulator(120.0); });
  QAction* connect_action = file->addAction(tr("&Connect to robot…"));
  connect_action->setShortcut(Qt::CTRL | Qt::Key_K);
  connect(connect_action, &QAction::triggered, this, &MainWindow::connect_dialog);
  QAction* simulated_robot = file->addAction(tr("Drive the simulated &robot"));
  connect(simulated_robot, &QAction::triggered, this, [this] { MainWindow::connect_robot({.simulated = true}); });
  QAction* exp = file->addAction(tr("&Export…"));
  exp->setShortcut(Qt::CTRL | Qt::Key_E);
  connect(exp, &QAction::triggered, this, &MainWindow::export_map);
  recent_menu_ = file->addMenu(tr("&Recent"));
  rebuild_recent_menu();
  file->addSeparator();
  QAction* quit = file->addAction(tr("&Quit"));
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);

  QMenu* view = menuBar()->addMenu(tr("&View"));
  auto* coloring = new QActionGroup(this);
  const std::array<std::pair<const char*, GroundColoring>, 4> colorings = {{{"&Texture (TDB)", GroundColoring::kTexture},
                                                                            {"&Color mesh", GroundColoring::kColorMesh},
                                                                            {"&Height", GroundColoring::kHeight},
                                                                            {"C&lass", GroundColoring::kClass}}};
  int key = Qt::Key_1;
  for (const auto& [name, mode] : colorings) {
    QAction* a = view->addAction(tr(name));
    a->setCheckable(true);
    a->setShortcut(key++);
    a->setChecked(mode == scene_->coloring());
    coloring->addAction(a);
    connect(a, &QAction::triggered, this, [this, m = mode] {
      scene_->set_coloring(m);
      QSettings().setValue(QStringLiteral("view/coloring"), static_cast<int>(m));
      view_->update();
    });
  }
  view->addSeparator();
  auto* cameras = new QActionGroup(this);
  const std::array<std::tuple<const char*, CameraMode, Qt::Key>, 3> modes = {{{"&Top view", CameraMode::kTop, Qt::Key_T},
                                                                              {"C&hase view", CameraMode::kChase, Qt::Key_C},
                                                                              {"Free &orbit", CameraMode::kOrbit, Qt::Key_O}}};
  for (const auto& [name, mode, k] : modes) {
    QAction* a = view->addAction(tr(name));
    a->setCheckable(true);
    a->setShortcut(k);
    a->setChecked(mode == scene_->camera_mode());
    cameras->addAction(a);
    connect(a, &QAction::triggered, this, [this, m = mode] {
      scene_->set_camera_mode(m);
      QSettings().setValue(QStringLiteral("view/camera"), static_cast<int>(m));
      view_->update();
    });
  }
  QAction* voxels = view->addAction(tr("&Voxels"));
  voxels->setCheckable(true);
  voxels->setChecked(true);
  voxels->setShortcut(Qt::Key_V);
  connect(voxels, &QAction::toggled, this, [this](bool on) {
    scene_->set_voxels_visible(on);
    view_->update();
  });
  QMenu* budget = view->addMenu(tr("Point &budget"));
  auto* budgets = new QActionGroup(this);
  const std::size_t current = QSettings().value(QStringLiteral("view/point_budget"), 250'000).toULongLong();
  scene_->set_point_budget(current);
  for (const std::size_t b : {std::size_t{250'000}, std::size_t{500'000}, std::size_t{1'000'000}, std::size_t{0}}) {
    QAction* a = budget->addAction(b == 0 ? tr("All voxels") : tr("%1 k voxels").arg(b / 1000));
    a->setCheckable(true);
    a->setChecked(b == current);
    budgets->addAction(a);
    connect(a, &QAction::triggered, this, [this, b] {
      scene_->set_point_budget(b);
      QSettings().setValue(QStringLiteral("view/point_budget"), static_cast<qulonglong>(b));
      view_->update();
    });
  }
  QAction* reset = view->addAction(tr("&Reset camera"));
  reset->setShortcut(Qt::Key_R);
  connect(reset, &QAction::triggered, this, [this] {
    scene_->reset_camera();
    view_->update();
  });
  view->addSeparator();
  for (QDockWidget* d : findChildren<QDockWidget*>()) view->addAction(d->toggleViewAction());

  QMenu* tools = menuBar()->addMenu(tr("&Tools"));
  measure_ = tools->addAction(tr("&Measure distance"));
  measure_->setCheckable(true);
  measure_->setShortcut(Qt::Key_M);
  connect(measure_, &QAction::toggled, this, &MainWindow::toggle_measure);

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  connect(help->addAction(tr("&Keyboard shortcuts")), &QAction::triggered, this, [this] {
    QMessageBox::information(this, tr("Keyboard shortcuts"),
                             tr("Space  play / pause\n.  step one batch\nEnd  back to live\n+ / −  speed\n"
                                "1–4  texture, color mesh, height, class\nT / C / O  top, chase, free orbit\n"
                                "V  voxels on / off\nR  reset camera\nM  measure distance\nCtrl+O  open log\nCtrl+M  open map\n"
                                "Ctrl+E  export\nCtrl+Q  quit"));
  });
  connect(help->addAction(tr("&About Terrascope")), &QAction::triggered, this, [this] {
    QMessageBox::about(this, tr("About Terrascope"),
                       tr("Terrascope — a live, photo-textured 3D terrain model for robot operators."));
  });
}

void MainWindow::keyPressEvent(QKeyEvent* e) {
  if (e->key() == Qt::Key_Plus || e->key() == Qt::Key_Minus) {
    const int i = speed_->currentIndex() + (e->key() == Qt::Key_Plus ? 1 : -1);
    speed_->setCurrentIndex(std::clamp(i, 0, speed_->count() - 1));
    return;
  }
  QMainWindow::keyPressEvent(e);
}

bool MainWindow::eventFilter(QObject* watched, QEvent* e) {
  // The window's keys (no window manager under Xvfb: nothing is active then, the keys still come).
  const bool ours = isActiveWindow() || QApplication::activeWindow() == nullptr;
  if (connection_ && ours && (e->type() == QEvent::KeyPress || e->type() == QEvent::KeyRelease)) {
    auto* k = static_cast<QKeyEvent*>(e);
    if (k->modifiers() == Qt::NoModifier && LinkPanel::is_drive_key(k->key())) {
      if (!k->isAutoRepeat()) link_panel_->drive_key(k->key(), e->type() == QEvent::KeyPress);
      return true;
    }
  }
  return QMainWindow::eventFilter(watched, e);
}

void MainWindow::changeEvent(QEvent* e) {
  // Another window took the keyboard: a key held now never comes up here, so the robot would
  // drive on by it. (Without a window manager, as under Xvfb, no window is ever active: nothing
  // changes.)
  if (e->type() == QEvent::ActivationChange && !isActiveWindow() && link_panel_ != nullptr) {
    link_panel_->release_drive_keys();
  }
  QMainWindow::changeEvent(e);
}

void MainWindow::end_live() {
  // The old live session and its link go before a new one binds the same ports.
  if (!connection_) return;
  link_panel_->set_connection(nullptr);
  if (session_ && session_->info().live) session_.reset();
  connection_.reset();
}

bool MainWindow::connect_robot(const RobotConnectionOptions& given) {
  end_live();
  RobotConnectionOptions options = given;
  // This station's epoch rises across its restarts (docs/link-security.md): kept with its data.
  if (options.state_file.empty() && !options.simulated) {
    const QString folder = QStandardPaths::writableLocation(QStandardPaths::AppLocalDataLocation);
    if (!folder.isEmpty() && QDir().mkpath(folder)) {
      options.state_file = std::filesystem::path(folder.toStdString()) / "operator.epoch";
    }
  }
  std::unique_ptr<RobotConnection> c;
  try {
    c = std::make_unique<RobotConnection>(options);
  } catch (const std::exception& e) {
    report_error(tr("Connect to robot"), QString::fromStdString(e.what()));
    return false;
  }
  const std::shared_ptr<RobotLink> link = c->link();
  const std::string what = c->description();
  SourceFactory open = [link, what](const SourceProgress&) -> std::unique_ptr<BatchSource> {
    // The robot's profile (its sensors) comes first on its stream: the session needs it.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(15);
    while (!link->rig()) {
      if (std::chrono::steady_clock::now() > deadline) {
        const LinkHealth h = link->health();
        throw IoError("no robot profile from " + what + " within 15 s" + (h.last_error.empty() ? "" : ": " + h.last_error));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return std::make_unique<LiveSource>(link, LiveSourceOptions{});
  };
  SessionOptions so{.texture = gpu::TextureBackend::kAuto, .autoplay = true, .speed = 1.0, .live = true};
  connection_ = std::move(c);
  link_panel_->set_connection(connection_.get());
  link_dock_->raise();
  adopt(std::make_unique<PlaybackSession>(open, SourceFactory{}, session_map_path(QStringLiteral("live")), so),
        tr("Live: %1").arg(QString::fromStdString(what)), QString());
  return true;
}

void MainWindow::connect_dialog() {
  QDialog dialog(this);
  dialog.setWindowTitle(tr("Connect to robot"));
  auto* form = new QFormLayout(&dialog);
  auto* host = new QLineEdit(QStringLiteral("127.0.0.1"), &dialog);
  auto* profile = new QLineEdit(&dialog);
  profile->setPlaceholderText(tr("optional: the robot sends its own"));
  auto* key = new QLineEdit(&dialog);
  key->setPlaceholderText(tr("optional: the profile names it; none: view only"));
  auto* simulated = new QCheckBox(tr("Start the simulated robot on this machine instead"), &dialog);
  form->addRow(tr("Robot address"), host);
  form->addRow(tr("Robot profile (TOML)"), profile);
  form->addRow(tr("Link key file"), key);
  form->addRow(simulated);
  form->addRow(new QLabel(tr("Ports: LiDAR 2368, position 8308, navigation 8310 (UDP, here); stream 8311 (TCP) and "
                             "commands 8312 (UDP) on the robot. docs/robot-link.md"),
                          &dialog));
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, &dialog);
  form->addRow(buttons);
  connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  if (dialog.exec() != QDialog::Accepted) return;
  RobotConnectionOptions o;
  o.host = host->text().trimmed().toStdString();
  o.profile = profile->text().trimmed().toStdString();
  o.key_file = key->text().trimmed().toStdString();
  o.simulated = simulated->isChecked();
  connect_robot(o);
}

std::filesystem::path MainWindow::sessions_folder() {
  return (QStandardPaths::writableLocation(QStandardPaths::CacheLocation) + QStringLiteral("/sessions")).toStdString();
}

std::filesystem::path MainWindow::session_map_path(const QString& name) const {
  const QString dir = QString::fromStdString(sessions_folder().string());
  QDir().mkpath(dir);
  const QString file = QStringLiteral("%1/%2-%3.terrain").arg(dir, name).arg(::getpid());
  return std::filesystem::path(file.toStdString());
}

bool MainWindow::open_log(const QString& path, const OpenOptions& options) {
  // A quick look before the old session goes (core/pipeline/source_registry.hpp, as the CLI
  // decides): the source checks the rest on the pipeline thread, and what was open stays when
  // it fails there.
  const std::filesystem::path input = path.toStdString();
  InputKind kind{};
  try {
    kind = identify_input(input);
  } catch (const InputError& e) {
    report_error(tr("Open log"), QString::fromStdString(e.what()));
    return false;
  }
  if (kind == InputKind::kMap) return open_map(path, options.speed);
  const InputKindInfo& info = input_kind_info(kind);
  SourceFactory open = [kind, input](const SourceProgress& progress) {
    return terrascope::open_log(kind, input, SourceOptions{.on_progress = progress});
  };
  SessionOptions so{.texture = info.cameras ? options.texture : gpu::TextureBackend::kOff, .autoplay = options.autoplay,
                    .speed = options.speed};
  if (session_clock_ns) so.clock = session_clock_ns;
  const QFileInfo fi(path);
  const QString title = kind == InputKind::kKittiRaw
                            ? tr("Playback: %1").arg(fi.fileName())
                            : tr("Playback: %1 (%2)").arg(fi.fileName(), QString::fromUtf8(info.name.data(),
                                                                                       static_cast<qsizetype>(info.name.size())));
  adopt(std::make_unique<PlaybackSession>(open, open, session_map_path(fi.fileName()), so), title,
        fi.absoluteFilePath(), kind);
  return true;
}

bool MainWindow::open_map(const QString& path, double speed) {
  if (!QFileInfo(path).isFile()) {
    report_error(tr("Open map"), tr("%1 is not a file.").arg(path));
    return false;
  }
  auto session = std::make_unique<PlaybackSession>(std::filesystem::path(path.toStdString()));
  session->set_speed(speed);
  adopt(std::move(session),
        tr("Map (view only): %1").arg(QFileInfo(path).fileName()), QFileInfo(path).absoluteFilePath(), InputKind::kMap);
  return true;
}

void MainWindow::open_simulator(double seconds, const OpenOptions& options) {
  SourceFactory open = [seconds](const SourceProgress&) {
    sim::SimConfig config = *sim::standard_drive("default", 1, seconds);
    return std::make_unique<sim::SimSource>(config);
  };
  SessionOptions so{.texture = options.texture, .autoplay = options.autoplay, .speed = options.speed};
  if (session_clock_ns) so.clock = session_clock_ns;
  adopt(std::make_unique<PlaybackSession>(open, open, session_map_path(QStringLiteral("simulator")), so),
        tr("Simulated robot (playback)"), QString());
}

void MainWindow::adopt(std::unique_ptr<PlaybackSession> session, const QString& mode, const QString& recent,
                       std::optional<InputKind> kind) {
  // The new session replaces the old one only once it has opened: a log that fails to open
  // leaves what was open intact.
  PlaybackSession* s = session.release();
  s->setParent(this);
  // Indexing a long log takes a while on the session's thread: say so meanwhile.
  statusBar()->showMessage(tr("Opening %1…").arg(mode));
  connect(s, &PlaybackSession::opened, this, [this, s, mode, recent, kind] {
    session_.reset(s);
    s->setParent(nullptr);
    if (!temp_map_.empty() && temp_map_ != s->map_path()) remove_map_files(temp_map_);
    temp_map_ = s->info().view_only ? std::filesystem::path() : s->map_path();
    statusBar()->clearMessage();
    mode_ = mode;
    input_kind_ = kind;
    if (!recent.isEmpty()) add_recent(recent);
    on_opened();
  });
  connect(s, &PlaybackSession::failed, this, [this, s](const QString& message) {
    statusBar()->clearMessage();
    if (session_.get() != s) {
      s->deleteLater();  // never opened: the old session stays
    }
    on_failed(message);
  });
  connect(s, &PlaybackSession::updates_ready, this, [this, s] {
    if (session_.get() == s) on_updates();
  });
  connect(s, &PlaybackSession::playback_finished, this, [this, s] {
    if (session_.get() == s) on_finished();
  });
  connect(s, &PlaybackSession::progress, this, [this, s](double f) {
    if (session_.get() != s) return;
    progress_->setFormat(tr("ahead %p%"));
    progress_->setVisible(f < 1.0);
    progress_->setValue(static_cast<int>(f * 100.0));
  });
  connect(s, &PlaybackSession::indexing, this, [this](double f) {
    progress_->setFormat(tr("indexing %p%"));
    progress_->setVisible(f < 1.0);
    progress_->setValue(static_cast<int>(f * 100.0));
  });
  s->start();
}

void MainWindow::on_opened() {
  stop_past_playback();
  query_pending_ = false;
  const SessionInfo& info = session_->info();
  scene_->clear();
  scene_->set_rig(info.rig);
  stats_->clear();
  rebasing_ = false;
  held_.clear();
  shown_voxels_ = 0;
  shown_batch_.reset();
  rejected_ = 0;
  pace_reported_ = false;
  live_dropped_ = 0;
  measure_points_.clear();
  last_pose_.reset();
  timeline_->setRange(0, static_cast<int>(seconds_between(info.begin_ns, info.end_ns) * 1e3));
  timeline_->setValue(0);
  if (info.has_images && info.rig) {
    std::vector<QString> names;
    for (const CameraCalibration& c : info.rig->cameras) names.push_back(QString::fromStdString(c.name));
    cameras_->set_cameras(names);
  } else {
    cameras_->show_message(info.view_only ? tr("A map file opened alone has no camera images") : tr("This log has no cameras"));
  }
  set_speed(session_->speed());
  mode_label_->setText(mode_);
  setWindowTitle(tr("Terrascope — %1").arg(info.name));
  update_transport();
  emit session_opened();
}

void MainWindow::on_updates() {
  if (!session_) return;
  std::vector<LiveUpdate> live = session_->take_live();
  for (LiveUpdate& u : live) {
    for (const BatchReport& r : u.folded) {  // live batches folded into this update
      rejected_ += r.registration.rejected ? 1U : 0U;
      stats_->add(r, seconds_between(session_->info().begin_ns, r.stamp_ns), 0);
      recent_batches_ms_.push_back(wall_.elapsed());
    }
    rejected_ += u.report.registration.rejected ? 1U : 0U;
    live_dropped_ = std::max(live_dropped_, u.report.source.batches_dropped);
    if (u.report.delta) {
      stats_->add(u.report, seconds_between(session_->info().begin_ns, u.report.stamp_ns), image_bytes(u.report.delta->images));
    }
    recent_batches_ms_.push_back(wall_.elapsed());
    while (recent_batches_ms_.size() > 20) recent_batches_ms_.pop_front();
    if (rebasing_) {
      held_.push_back(std::move(u));
    } else if (!session_->viewing_past()) {
      apply_live(u);
    }
  }
  if (std::optional<PastView> past = session_->take_past()) {
    query_pending_ = false;
    show_past(*past);
    if (rebasing_) {
      for (const LiveUpdate& u : held_) {
        if (u.report.store.map_index > past->map_batch) apply_live(u);
      }
      held_.clear();
      rebasing_ = false;
    }
    emit past_shown();
  }
  update_transport();
  request_render();
}

void MainWindow::request_render() {
  // New batches come at 10 Hz; a frame in software GL takes 100–400 ms. Rendering at most every
  // 2 frame times keeps the view within half a core, leaving the rest to the pipeline (and to
  // the simulated robot, live) — and never more often than 30 times a second.
  if (render_timer_->isActive()) return;
  const double interval_ms = std::max(1000.0 / 30.0, 2.0 * last_render_ms_);
  const double wait_ms = interval_ms - static_cast<double>(since_render_.elapsed());
  if (wait_ms <= 0.0) {
    view_->update();
  } else {
    render_timer_->start(static_cast<int>(wait_ms));
  }
}

void MainWindow::apply_live(const LiveUpdate& u) {
  const TerrainDelta& d = *u.report.delta;
  scene_->apply(d);
  const SessionInfo& info = session_->info();
  telemetry_->show_time(u.report.stamp_ns, info.begin_ns);
  std::optional<double> track_speed;
  if (d.T_world_lidar) {
    if (last_pose_ && u.report.stamp_ns > last_pose_->first) {
      track_speed = (d.T_world_lidar->translation() - last_pose_->second).head<2>().norm() /
                    seconds_between(last_pose_->first, u.report.stamp_ns);
    }
    last_pose_ = {u.report.stamp_ns, d.T_world_lidar->translation()};
  }
  if (!d.nav.empty()) {
    telemetry_->show_nav(d.nav.back(), track_speed);
  } else {
    telemetry_->show_nav_missing();
  }
  if (d.T_world_lidar) telemetry_->show_pose(*d.T_world_lidar);
  double rate = 0.0;
  if (recent_batches_ms_.size() > 1) {
    rate = 1e3 * static_cast<double>(recent_batches_ms_.size() - 1) /
           static_cast<double>(std::max<qint64>(1, recent_batches_ms_.back() - recent_batches_ms_.front()));
  }
  telemetry_->show_report(u.report, rate);
  telemetry_->show_counts(u.voxels_total, rejected_, std::max(session_->totals().batches_dropped, live_dropped_));
  if (!d.images.empty()) cameras_->show_images(d.images);
  shown_voxels_ = u.voxels_total;
  shown_batch_ = u.report.store.map_index;
  shown_time_ns_ = u.report.stamp_ns;
}

void MainWindow::show_past(const PastView& v) {
  if (!v.state) return;
  scene_->show(*v.state, v.trajectory);
  const SessionInfo& info = session_->info();
  telemetry_->show_time(v.state->pose ? v.state->pose->stamp_ns : v.at_ns, info.begin_ns);
  if (!v.nav.empty()) {
    telemetry_->show_nav(v.nav.back());
  } else {
    telemetry_->show_nav_missing();
  }
  if (v.state->pose && v.state->pose->T_world_lidar) telemetry_->show_pose(*v.state->pose->T_world_lidar);
  telemetry_->show_counts(v.voxels_total, rejected_, std::max(session_->totals().batches_dropped, live_dropped_));
  telemetry_->show_past_batch(v.map_batch);
  if (!v.images.empty()) cameras_->show_images(v.images);
  shown_voxels_ = v.voxels_total;
  shown_batch_ = v.map_batch;
  shown_time_ns_ = v.state->pose ? v.state->pose->stamp_ns : v.at_ns;
}

void MainWindow::on_finished() {
  update_transport();
  statusBar()->showMessage(tr("End of the log: %1 voxels").arg(shown_voxels_), 5000);
  emit playback_finished();
}

void MainWindow::on_failed(const QString& message) {
  report_error(tr("Terrascope"), message);
  update_transport();
}

void MainWindow::seek_seconds(double t_s) {
  if (!session_) return;
  stop_past_playback();
  const auto t = session_->info().begin_ns + static_cast<std::int64_t>(t_s * 1e9);
  if (!session_->info().view_only && t > session_->processed_ns()) {
    rebasing_ = false;  // running ahead: the view keeps following the live deltas
  }
  session_->seek(t);
  update_transport();
}

void MainWindow::set_speed(double speed) {
  const auto nearest = std::min_element(kSpeeds.begin(), kSpeeds.end(),
                                        [speed](double a, double b) { return std::abs(a - speed) < std::abs(b - speed); });
  speed_->setCurrentIndex(static_cast<int>(std::distance(kSpeeds.begin(), nearest)));
}

QString MainWindow::shown_pace_warning() const { return pace_label_->isVisible() ? pace_label_->text() : QString(); }

double MainWindow::shown_speed() const { return kSpeeds[static_cast<std::size_t>(std::max(0, speed_->currentIndex()))]; }

bool MainWindow::playing() const { return past_playing_ || (session_ && session_->playing()); }

void MainWindow::set_playing(bool playing) {
  if (!session_) return;
  if (playing) {
    if (session_->viewing_past() || session_->info().view_only) {
      start_past_playback();
    } else {
      session_->play();
    }
  } else {
    stop_past_playback();
    session_->pause();
  }
  update_transport();
}

void MainWindow::start_past_playback() {
  const SessionInfo& info = session_->info();
  past_from_ns_ = shown_time_ns_ > 0 && shown_time_ns_ < info.end_ns ? shown_time_ns_ : info.begin_ns;
  past_clock_.start();
  past_clock_start_ms_ = playback_clock_ms ? playback_clock_ms() : 0;
  past_playing_ = true;
  past_timer_->start();
}

void MainWindow::stop_past_playback() {
  past_playing_ = false;
  if (past_timer_ != nullptr) past_timer_->stop();
}

// One step of playback through the map: the next past view is asked for once the last one is
// shown (each is a query of the whole map on the session's thread), at the time the clock says.
void MainWindow::past_tick() {
  if (!session_ || !past_playing_ || query_pending_) return;
  const SessionInfo& info = session_->info();
  const double speed = speed_->currentData().toDouble();
  const std::int64_t elapsed_ms = playback_clock_ms ? playback_clock_ms() - past_clock_start_ms_ : past_clock_.elapsed();
  const auto t = past_from_ns_ + static_cast<std::int64_t>(static_cast<double>(elapsed_ms) * 1e6 * speed);
  const std::int64_t newest = info.view_only ? info.end_ns : session_->processed_ns();
  if (t >= newest) {
    stop_past_playback();
    if (info.view_only) {
      session_->seek(newest);
      query_pending_ = true;
    } else {
      rebasing_ = true;  // back to live: the newest state, then the pipeline's batches again
      held_.clear();
      session_->play();
    }
    update_transport();
    return;
  }
  session_->seek(t);
  query_pending_ = true;
}

void MainWindow::update_transport() {
  const bool open = session_ != nullptr;
  const bool view_only = open && session_->info().view_only;
  const bool live = open && session_->info().live;  // the robot sets the pace
  play_->setEnabled(open && !live);
  step_->setEnabled(open && !view_only && !live);
  speed_->setEnabled(open && !live);
  timeline_->setEnabled(open);
  live_->setEnabled(open);
  play_->setText(open && playing() ? tr("Pause") : tr("Play"));
  if (!open) {
    time_label_->setText(tr("no log"));
    return;
  }
  const SessionInfo& info = session_->info();
  const double t = seconds_between(info.begin_ns, shown_time_ns_ > 0 ? shown_time_ns_ : info.begin_ns);
  // Live, the session's end is its newest batch.
  const std::int64_t end_ns = info.live ? std::max(info.begin_ns, session_->processed_ns()) : info.end_ns;
  const double total = seconds_between(info.begin_ns, end_ns);
  if (info.live && !slider_dragging_) timeline_->setRange(0, static_cast<int>(total * 1e3));
  if (!slider_dragging_) timeline_->setValue(static_cast<int>(t * 1e3));
  const double processed = session_->processed_ns() > info.begin_ns ? seconds_between(info.begin_ns, session_->processed_ns()) : 0.0;
  time_label_->setText(tr("%1 / %2 s (mapped %3)%4")
                           .arg(t, 0, 'f', 1)
                           .arg(total, 0, 'f', 1)
                           .arg(processed, 0, 'f', 1)
                           .arg(session_->viewing_past() ? tr("  PAST") : QString()));
}

void MainWindow::update_status() {
  if (render_frames_ > 0) {
    fps_label_->setText(tr("render %1 ms, %2 k of %3 k voxels drawn")
                            .arg(render_ms_sum_ / static_cast<double>(render_frames_), 0, 'f', 0)
                            .arg(scene_->counts().voxels_drawn / 1000)
                            .arg(scene_->counts().voxels / 1000));
  }
  render_ms_sum_ = 0.0;
  render_frames_ = 0;
  if (session_ && recent_batches_ms_.size() > 1) {
    // Log seconds per wall second over the last batches (0.1 s each).
    const double wall_s = static_cast<double>(recent_batches_ms_.back() - recent_batches_ms_.front()) * 1e-3;
    if (wall_s > 0) rtf_label_->setText(tr("pipeline %1× real time").arg(0.1 * static_cast<double>(recent_batches_ms_.size() - 1) / wall_s, 0, 'f', 2));
  }
  update_pace();
  if (session_) {
    // Live, the newest report's count; a log's comes with its totals.
    dropped_label_->setText(tr("dropped %1").arg(std::max(session_->totals().batches_dropped, live_dropped_)));
  }
  if (const auto rss = resident_set_bytes()) {
    memory_label_->setText(tr("%1 MB").arg(static_cast<double>(*rss) / 1e6, 0, 'f', 0));
    telemetry_->show_memory(static_cast<double>(*rss) / 1e6);
  }
  update_transport();
}

// Says when playback of a log cannot keep the speed asked for (processing is slower): in the
// status bar while it lasts, and once per session on standard error.
void MainWindow::update_pace() {
  std::optional<PlaybackPace> pace;
  if (session_ && !session_->info().live && !session_->info().view_only && !session_->finished() &&
      !session_->viewing_past()) {
    pace = session_->pace();
  }
  const bool behind = pace && pace->behind();
  pace_label_->setVisible(behind);
  if (!behind) return;
  pace_label_->setText(tr("playing at %1× — cannot keep the %2× asked for").arg(pace->kept, 0, 'f', 2).arg(pace->asked));
  if (!pace_reported_) {
    std::fprintf(stderr, "terrascope: playback cannot keep the %g× asked for (it keeps %.2f×: processing is slower)\n",
                 pace->asked, pace->kept);
    pace_reported_ = true;
  }
}

void MainWindow::report_error(const QString& title, const QString& message) {
  last_error_ = message;
  std::fprintf(stderr, "terrascope: %s\n", message.toLocal8Bit().constData());
  emit error_reported(message);
  if (!quiet_errors) QMessageBox::warning(this, title, message);
}

void MainWindow::add_recent(const QString& path) {
  QSettings settings;
  QStringList recent = settings.value(QStringLiteral("recent")).toStringList();
  recent.removeAll(path);
  recent.prepend(path);
  while (recent.size() > kMaxRecent) recent.removeLast();
  settings.setValue(QStringLiteral("recent"), recent);
  rebuild_recent_menu();
}

void MainWindow::rebuild_recent_menu() {
  recent_menu_->clear();
  const QStringList recent = QSettings().value(QStringLiteral("recent")).toStringList();
  for (const QString& path : recent) {
    connect(recent_menu_->addAction(path), &QAction::triggered, this, [this, path] { open_log(path); });
  }
  recent_menu_->setEnabled(!recent.isEmpty());
}

void MainWindow::open_dialog_log() {
  // A folder (KITTI raw drive, simulator recording) or a file (Velodyne capture, map).
  QFileDialog dialog(this, tr("Open a log: a KITTI raw drive or simulator recording folder, or a Velodyne capture"));
  dialog.setFileMode(QFileDialog::AnyFile);
  dialog.setNameFilter(tr("Logs (*.pcap *.pcapng *.terrain);;All files (*)"));
  if (dialog.exec() == QDialog::Accepted && !dialog.selectedFiles().isEmpty()) open_log(dialog.selectedFiles().front());
}

void MainWindow::open_dialog_map() {
  const QString file = QFileDialog::getOpenFileName(this, tr("Open a map file"), QString(), tr("Maps (*.terrain)"));
  if (!file.isEmpty()) open_map(file);
}

void MainWindow::export_map() {
  if (!session_) return;
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Export the terrain shown into a folder"));
  if (!dir.isEmpty()) export_to(dir);
}

void MainWindow::export_to(const QString& dir) {
  if (!session_ || !shown_batch_) {
    report_error(tr("Export"), tr("Nothing is shown yet."));
    return;
  }
  if (export_thread_.joinable()) export_thread_.join();
  const std::filesystem::path map = session_->map_path();
  const MapOpen mode = session_->info().view_only ? MapOpen::kView : MapOpen::kRead;
  const std::int64_t batch = *shown_batch_;
  const std::filesystem::path out = dir.toStdString();
  statusBar()->showMessage(tr("Exporting batch %1 to %2…").arg(batch).arg(dir));
  export_thread_ = std::thread([this, map, mode, batch, out] {
    QString error, summary;
    try {
      const MapStore store(map, mode);
      const MapExportCounts n = terrascope::export_map(store, MapMoment{.batch = batch}, out);
      summary = tr("Exported %1 voxels (%2 ground), %3 nodes, %4 textures to %5")
                    .arg(n.voxels)
                    .arg(n.ground_voxels)
                    .arg(n.nodes)
                    .arg(n.textures)
                    .arg(QString::fromStdString(out.string()));
    } catch (const std::exception& ex) {
      error = QString::fromStdString(ex.what());
    } catch (...) {
      error = tr("internal error: an exception of unknown type");
    }
    QMetaObject::invokeMethod(
        this,
        [this, error, summary] {
          if (error.isEmpty()) {
            statusBar()->showMessage(summary, 10000);
          } else {
            report_error(tr("Export"), error);
          }
          emit export_finished(error, summary);
        },
        Qt::QueuedConnection);
  });
}

void MainWindow::set_measuring(bool on) { measure_->setChecked(on); }

std::optional<Eigen::Vector3d> MainWindow::measured() const {
  if (measure_points_.size() != 2) return std::nullopt;
  return measure_points_[1] - measure_points_[0];
}

void MainWindow::toggle_measure(bool on) {
  view_->set_click_capture(on);
  measure_points_.clear();
  measure_label_->setText(on ? tr("Measure: click two points") : QString());
}

void MainWindow::measure_click(int x, int y) {
  vtkNew<vtkCellPicker> picker;
  picker->SetTolerance(0.002);
  if (picker->Pick(x, y, 0.0, view_->renderer()) == 0) {
    measure_label_->setText(tr("Measure: nothing there"));
    return;
  }
  const double* p = picker->GetPickPosition();
  if (measure_points_.size() >= 2) measure_points_.clear();
  measure_points_.emplace_back(p[0], p[1], p[2]);
  if (measure_points_.size() == 1) {
    measure_label_->setText(tr("Measure: from %1, %2, %3 m…").arg(p[0], 0, 'f', 2).arg(p[1], 0, 'f', 2).arg(p[2], 0, 'f', 2));
  } else {
    const Eigen::Vector3d d = measure_points_[1] - measure_points_[0];
    measure_label_->setText(tr("Measure: %1 m (horizontal %2 m, rise %3 m)")
                                .arg(d.norm(), 0, 'f', 2)
                                .arg(d.head<2>().norm(), 0, 'f', 2)
                                .arg(d.z(), 0, 'f', 2));
  }
}

void MainWindow::closeEvent(QCloseEvent* e) {
  QSettings settings;
  settings.setValue(QStringLiteral("window/geometry"), saveGeometry());
  settings.setValue(QStringLiteral("window/state"), saveState());
  QMainWindow::closeEvent(e);
}

}  // namespace terrascope::ui
