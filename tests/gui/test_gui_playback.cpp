// The operator application under a real X server (Xvfb, Mesa GL): a log plays to the end, the
// window is grabbed and the picture is checked for what it must contain; scrubbing back to the
// middle shows the voxel count that `terrascope-cli build` printed for that batch.
//
// Pixel classes come from the class colouring, whose colours are known: ground brown (lit, so
// its brightness varies but not its hue) and nonground voxels pure green (unlit).

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <QApplication>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QImage>
#include <QLabel>
#include <QStandardPaths>
#include <QTimer>
#include <QKeyEvent>
#include <QMouseEvent>
#include <QWheelEvent>

#include "core/logs/kitti_raw_reader.hpp"
#include "core/link/link_recording.hpp"
#include "core/logs/pcap_reader.hpp"
#include "core/pipeline/source_registry.hpp"
#include "core/store/map_store.hpp"
#include "core/logs/velodyne_pcap_source.hpp"
#include "ui/terrain_scene.hpp"
#include "ui/camera_panel.hpp"
#include "ui/main_window.hpp"
#include "ui/telemetry_panel.hpp"
#include "ui/vtk_view_widget.hpp"

namespace terrascope::ui {
namespace {

namespace fs = std::filesystem;

const fs::path kKitti = fs::path(TERRASCOPE_DATA_DIR) / "kitti-raw-0013/2011_09_26/2011_09_26_drive_0013_sync";
const fs::path kOut = fs::path(TERRASCOPE_GUI_OUT);

// Runs the event loop until `done` or the timeout; true when done.
bool wait_for(const std::function<bool()>& done, int timeout_ms) {
  QElapsedTimer t;
  t.start();
  while (!done()) {
    if (t.elapsed() > timeout_ms) return false;
    QApplication::processEvents(QEventLoop::AllEvents, 50);
  }
  return true;
}

struct PixelCounts {
  double ground = 0.0, voxels = 0.0, background = 0.0;
  std::size_t total = 0;
};

bool is_ground_class(QRgb p) {
  const double r = qRed(p), g = qGreen(p), b = qBlue(p);
  if (r < 25) return false;
  const double gr = g / r, br = b / r;  // the brown (0.62, 0.52, 0.36) lit: ratios 0.84, 0.58
  return gr > 0.74 && gr < 0.94 && br > 0.45 && br < 0.72;
}

bool is_voxel_class(QRgb p) {  // (40, 170, 60), unlit
  return std::abs(qRed(p) - 40) < 14 && std::abs(qGreen(p) - 170) < 14 && std::abs(qBlue(p) - 60) < 14;
}

bool is_background(QRgb p) { return qBlue(p) > qRed(p) + 12 && qBlue(p) >= qGreen(p); }  // the blue-grey gradient

PixelCounts classify(const QImage& image) {
  PixelCounts c;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const QRgb p = image.pixel(x, y);
      c.ground += is_ground_class(p) ? 1.0 : 0.0;
      c.voxels += is_voxel_class(p) ? 1.0 : 0.0;
      c.background += is_background(p) ? 1.0 : 0.0;
      ++c.total;
    }
  }
  const auto n = static_cast<double>(c.total);
  c.ground /= n;
  c.voxels /= n;
  c.background /= n;
  return c;
}

// Ground pixels (by the class picture) whose texture-mode colour is a camera's: neither the
// slate of unseen ground (blue above red) nor unchanged.
double textured_fraction(const QImage& cls, const QImage& tex) {
  double ground = 0.0, textured = 0.0;
  for (int y = 0; y < cls.height(); ++y) {
    for (int x = 0; x < cls.width(); ++x) {
      if (!is_ground_class(cls.pixel(x, y))) continue;
      ground += 1.0;
      const QRgb p = tex.pixel(x, y);
      textured += (qBlue(p) <= qRed(p) + 8) && !is_ground_class(p) ? 1.0 : 0.0;
    }
  }
  return ground > 0 ? textured / ground : 0.0;
}

double image_stddev(const QImage& image) {
  double sum = 0.0, sum2 = 0.0;
  std::size_t n = 0;
  for (int y = 0; y < image.height(); y += 2) {
    for (int x = 0; x < image.width(); x += 2) {
      const double v = qGray(image.pixel(x, y));
      sum += v;
      sum2 += v * v;
      ++n;
    }
  }
  const double mean = sum / static_cast<double>(n);
  return std::sqrt(std::max(0.0, sum2 / static_cast<double>(n) - mean * mean));
}

// The running totals `terrascope-cli build` prints, by batch.
std::map<long, long> cli_running_totals(const fs::path& log, const std::string& tag) {
  const fs::path map = kOut / (tag + "-cli.terrain");
  for (const char* s : {"", "-wal", "-shm"}) fs::remove(map.string() + s);
  const std::string cmd = std::string(TERRASCOPE_CLI) + " build '" + log.string() + "' --map '" + map.string() +
                          "' --texture off 2>&1";
  std::map<long, long> totals;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return totals;
  char line[1024];
  const std::regex re(R"(batch +(\d+) +t .* new +\d+ +total +(\d+))");
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    std::cmatch m;
    if (std::regex_search(line, m, re)) totals[std::stol(m[1].str())] = std::stol(m[2].str());
  }
  ::pclose(pipe);
  return totals;
}

struct Expectations {
  double min_ground = 0.0, min_voxels = 0.0, min_textured = 0.0;
  double lidar_height_m = 0.0;  // above the ground, for the distance tool's check (0: skip it)
};

// Shows the window and plays `log` at 8×; `finished` turns true at the end of playback.
void open_at_8x(MainWindow& w, const fs::path& log, gpu::TextureBackend texture, bool& finished) {
  w.quiet_errors = true;
  w.resize(1280, 800);
  w.show();
  ASSERT_TRUE(w.open_log(QString::fromStdString(log.string()), {.texture = texture, .speed = 8.0, .autoplay = true}));
  QObject::connect(&w, &MainWindow::playback_finished, [&finished] { finished = true; });
}

// `seconds` of the simulator's default drive, recorded by terrascope-sim into `log`.
void record_sim(const fs::path& log, double seconds) {
  fs::remove_all(log);
  const std::string cmd = std::string(TERRASCOPE_SIM) + " record --seconds " + std::to_string(seconds) + " --out '" +
                          log.string() + "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

void play_check_and_scrub(const fs::path& log, const std::string& tag, const Expectations& expect) {
  MainWindow w;
  bool finished = false;
  ASSERT_NO_FATAL_FAILURE(open_at_8x(w, log, gpu::TextureBackend::kCpu, finished));
  ASSERT_TRUE(wait_for([&] { return finished || !w.last_error().isEmpty(); }, 600'000)) << "playback did not end";
  ASSERT_TRUE(w.last_error().isEmpty()) << w.last_error().toStdString();
  wait_for([] { return false; }, 300);  // the last frame

  // The picture: ground and voxels, by their class colours, from the same camera.
  w.scene()->set_coloring(GroundColoring::kClass);
  const QImage cls = w.view()->grabFramebuffer();
  w.scene()->set_coloring(GroundColoring::kTexture);
  const QImage tex = w.view()->grabFramebuffer();
  w.grab().save(QString::fromStdString((kOut / (tag + "-end.png")).string()));
  cls.save(QString::fromStdString((kOut / (tag + "-end-class.png")).string()));
  const PixelCounts c = classify(cls);
  const double textured = textured_fraction(cls, tex);
  std::printf("%s: view %zu px: ground %.1f %%, voxels %.1f %%, background %.1f %%; textured ground %.1f %%\n", tag.c_str(),
              c.total, 100 * c.ground, 100 * c.voxels, 100 * c.background, 100 * textured);
  EXPECT_GE(c.ground, expect.min_ground);
  EXPECT_GE(c.voxels, expect.min_voxels);
  EXPECT_GE(textured, expect.min_textured);

  // The camera thumbnails hold real pictures, and telemetry shows the last batch's fix.
  ASSERT_GE(w.cameras()->thumbnails(), 1U);
  const QImage cam = w.cameras()->image(0);
  ASSERT_FALSE(cam.isNull());
  EXPECT_GT(image_stddev(cam), 15.0);
  {  // a click on the thumbnail opens the image at full size
    QWidget* thumb = w.cameras()->thumbnail(0);
    ASSERT_NE(thumb, nullptr);
    const QPointF at(thumb->width() / 2.0, thumb->height() / 2.0);
    QMouseEvent release(QEvent::MouseButtonRelease, at, thumb->mapToGlobal(at), Qt::LeftButton, Qt::NoButton,
                        Qt::NoModifier);
    QApplication::sendEvent(thumb, &release);
    QApplication::processEvents();
    const QLabel* enlarged = w.cameras()->findChild<QLabel*>(QStringLiteral("enlarged"));
    ASSERT_NE(enlarged, nullptr);
    EXPECT_EQ(enlarged->pixmap().size(), cam.size());
    enlarged->window()->close();
  }
  KittiRawReader reader(log, KittiReaderOptions{.load_images = false});
  const SensorBatch last = reader.read(reader.size() - 1);
  ASSERT_FALSE(last.nav.empty());
  const std::string latlon = w.telemetry()->value(QStringLiteral("Lat / lon")).toStdString();
  double lat = 0, lon = 0;
  ASSERT_EQ(std::sscanf(latlon.c_str(), "%lf°, %lf°", &lat, &lon), 2) << latlon;
  EXPECT_NEAR(lat, last.nav.back().lat_deg, 1e-7);
  EXPECT_NEAR(lon, last.nav.back().lon_deg, 1e-7);
  EXPECT_EQ(w.shown_batch(), static_cast<std::int64_t>(reader.size() - 1));

  // The distance tool in the top view (camera 70 m above the LiDAR, VTK's 30° view angle):
  // two clicks 200 px apart across the view are 200 px × 2 · (70 m + the LiDAR's height over
  // the ground) · tan 15° / view height apart on the ground, give or take the ground's relief.
  if (expect.lidar_height_m > 0.0) {
    w.scene()->set_camera_mode(CameraMode::kTop);
    w.set_measuring(true);
    wait_for([] { return false; }, 300);
    const QPointF centre(w.view()->width() / 2.0, w.view()->height() / 2.0);
    for (const double dx : {-100.0, 100.0}) {
      const QPointF at = centre + QPointF(dx, 0.0);
      QMouseEvent press(QEvent::MouseButtonPress, at, w.view()->mapToGlobal(at), Qt::LeftButton, Qt::LeftButton,
                        Qt::NoModifier);
      QApplication::sendEvent(w.view(), &press);
    }
    ASSERT_TRUE(w.measured().has_value());
    const double expected = 200.0 * 2.0 * (70.0 + expect.lidar_height_m) * std::tan(15.0 * std::numbers::pi / 180.0) /
                            w.view()->height();
    std::printf("%s: measured %.2f m across 200 px of the top view (camera geometry: %.2f m)\n", tag.c_str(),
                w.measured()->head<2>().norm(), expected);
    EXPECT_NEAR(w.measured()->head<2>().norm(), expected, 0.1 * expected);
    w.set_measuring(false);
    w.scene()->set_camera_mode(CameraMode::kChase);
  }

  // Scrub back to the middle: the view shows the terrain of then, with the CLI's count.
  const std::map<long, long> totals = cli_running_totals(log, tag);
  ASSERT_EQ(totals.size(), reader.size());
  EXPECT_EQ(static_cast<long>(w.shown_voxels()), totals.rbegin()->second);
  bool past = false;
  QObject::connect(&w, &MainWindow::past_shown, [&] { past = true; });
  const double middle_s = static_cast<double>(reader.stamp_ns(reader.size() / 2) - reader.stamp_ns(0)) * 1e-9;
  w.seek_seconds(middle_s);
  ASSERT_TRUE(wait_for([&] { return past; }, 120'000));
  wait_for([] { return false; }, 300);
  w.grab().save(QString::fromStdString((kOut / (tag + "-middle.png")).string()));
  ASSERT_TRUE(w.shown_batch().has_value());
  const long batch = static_cast<long>(*w.shown_batch());
  EXPECT_EQ(batch, static_cast<long>(reader.size() / 2));
  ASSERT_TRUE(totals.count(batch));
  EXPECT_EQ(static_cast<long>(w.shown_voxels()), totals.at(batch)) << "batch " << batch;
  EXPECT_LT(w.shown_voxels(), static_cast<std::size_t>(totals.rbegin()->second));
  EXPECT_EQ(w.telemetry()->value(QStringLiteral("Voxels")).toLong(), totals.at(batch));

  // File > Export… writes what the view shows: every voxel of then in voxels.ply.
  const fs::path exported = kOut / (tag + "-export");
  fs::remove_all(exported);
  bool exported_done = false;
  QString export_error;
  QObject::connect(&w, &MainWindow::export_finished, [&](const QString& error, const QString&) {
    exported_done = true;
    export_error = error;
  });
  w.export_to(QString::fromStdString(exported.string()));
  ASSERT_TRUE(wait_for([&] { return exported_done; }, 120'000));
  ASSERT_TRUE(export_error.isEmpty()) << export_error.toStdString();
  EXPECT_TRUE(fs::exists(exported / "ground.glb"));
  std::ifstream ply(exported / "voxels.ply", std::ios::binary);
  std::string header_line;
  long vertices = -1;
  while (std::getline(ply, header_line) && header_line != "end_header") {
    std::sscanf(header_line.c_str(), "element vertex %ld", &vertices);
  }
  EXPECT_EQ(vertices, totals.at(batch));

  // Play from the middle: the view goes on through the map's batches, in order, to the newest.
  std::vector<std::int64_t> replayed;
  auto replay = QObject::connect(&w, &MainWindow::past_shown, [&] { replayed.push_back(w.shown_batch().value_or(-1)); });
  // Each past view is a query of the whole map; the playback clock moves 0.5 s a step, so the
  // views on the way do not depend on how fast those queries are (beside other tests they took
  // longer than the rest of the log at 1×, and playback went straight to the newest batch).
  std::int64_t clock_ms = 0;
  w.playback_clock_ms = [&] { return clock_ms += 500; };
  w.set_speed(1.0);
  w.set_playing(true);
  EXPECT_TRUE(w.playing());
  const auto last_batch = static_cast<std::int64_t>(reader.size() - 1);
  ASSERT_TRUE(wait_for([&] { return !replayed.empty() && replayed.back() == last_batch; }, 300'000));
  QObject::disconnect(replay);
  EXPECT_TRUE(std::is_sorted(replayed.begin(), replayed.end()));
  EXPECT_GE(replayed.front(), batch);
  // Past views between the middle and the newest batch on the way.
  EXPECT_GE(std::count_if(replayed.begin(), replayed.end(), [&](std::int64_t b) { return b > batch && b < last_batch; }), 1);
  EXPECT_EQ(static_cast<long>(w.shown_voxels()), totals.rbegin()->second);

  // The CLI's map of the same log, opened alone (view only): the whole map, then the middle.
  MainWindow viewer;
  viewer.quiet_errors = true;
  viewer.show();
  bool shown = false;
  QObject::connect(&viewer, &MainWindow::past_shown, [&] { shown = true; });
  ASSERT_TRUE(viewer.open_map(QString::fromStdString((kOut / (tag + "-cli.terrain")).string())));
  ASSERT_TRUE(wait_for([&] { return shown || !viewer.last_error().isEmpty(); }, 120'000));
  ASSERT_TRUE(viewer.last_error().isEmpty()) << viewer.last_error().toStdString();
  EXPECT_EQ(static_cast<long>(viewer.shown_voxels()), totals.rbegin()->second);
  EXPECT_EQ(viewer.cameras()->message(), QStringLiteral("A map file opened alone has no camera images"));
  shown = false;
  viewer.seek_seconds(middle_s);
  ASSERT_TRUE(wait_for([&] { return shown; }, 120'000));
  EXPECT_EQ(static_cast<long>(viewer.shown_voxels()), totals.at(batch));
}

TEST(GuiPlayback, SimulatorRecordingPlaysToTheEndAndScrubsBack) {
  const fs::path log = kOut / "sim-recording";
  ASSERT_NO_FATAL_FAILURE(record_sim(log, 6));
  play_check_and_scrub(log, "sim", {.min_ground = 0.25, .min_voxels = 0.005, .min_textured = 0.3, .lidar_height_m = 1.9});
}

TEST(GuiPlayback, KittiSamplePlaysToTheEndAndScrubsBack) {
  if (!fs::exists(kKitti)) GTEST_SKIP() << "KITTI sample not found at " << kKitti << " (../shared/data is absent)";
  play_check_and_scrub(kKitti, "kitti", {.min_ground = 0.25, .min_voxels = 0.005, .min_textured = 0.3});
}

// While a recording plays at 8×, wheel events (zoom) reach the view every 250 ms: every one is
// answered by a frame. Prints the input-to-frame latency and the render time per frame (what
// the README reports; no timed assert).
TEST(GuiPlayback, TheViewAnswersInputDuringPlaybackAt8x) {
  const fs::path log = kOut / "sim-recording-input";
  ASSERT_NO_FATAL_FAILURE(record_sim(log, 4));
  MainWindow w;
  bool finished = false;
  ASSERT_NO_FATAL_FAILURE(open_at_8x(w, log, gpu::TextureBackend::kCpu, finished));
  std::vector<double> latencies_ms, frames_ms;
  QElapsedTimer clock;
  clock.start();
  std::optional<qint64> sent_at;
  QObject::connect(w.view(), &VtkViewWidget::rendered, [&](double ms) {
    frames_ms.push_back(ms);
    if (sent_at) {
      latencies_ms.push_back(static_cast<double>(clock.elapsed() - *sent_at));
      sent_at.reset();
    }
  });
  qint64 next_input = 500;
  std::size_t inputs = 0;
  ASSERT_TRUE(wait_for(
      [&] {
        if (!sent_at && clock.elapsed() >= next_input && !finished) {
          const QPointF centre(w.view()->width() / 2.0, w.view()->height() / 2.0);
          QWheelEvent wheel(centre, w.view()->mapToGlobal(centre), QPoint(), QPoint(0, (inputs % 2) != 0U ? 120 : -120),
                            Qt::NoButton, Qt::NoModifier, Qt::NoScrollPhase, false);
          sent_at = clock.elapsed();
          QApplication::sendEvent(w.view(), &wheel);
          ++inputs;
          next_input = clock.elapsed() + 250;
        }
        return finished && !sent_at;
      },
      600'000));
  ASSERT_GE(inputs, 3U);
  EXPECT_EQ(latencies_ms.size(), inputs);  // every input got its frame
  std::sort(latencies_ms.begin(), latencies_ms.end());
  std::sort(frames_ms.begin(), frames_ms.end());
  std::printf("input to frame during 8x playback: %zu inputs, median %.0f ms, max %.0f ms; render median %.0f ms, "
              "p90 %.0f ms over %zu frames\n",
              latencies_ms.size(), latencies_ms[latencies_ms.size() / 2], latencies_ms.back(),
              frames_ms[frames_ms.size() / 2], frames_ms[frames_ms.size() * 9 / 10], frames_ms.size());
}

// A Velodyne capture without navigation plays as sensor-frame sweeps: the view shows each
// sweep's points, the camera dock and telemetry say what the log lacks.
TEST(GuiPlayback, AVelodyneCaptureWithoutNavigationPlaysAsSensorFrameSweeps) {
  const fs::path capture = fs::path(TERRASCOPE_DATA_DIR) / "velodyne-pcap-mrpt/sample_velodyne_hdl32.pcap";
  if (!fs::exists(capture)) GTEST_SKIP() << "Velodyne capture not found at " << capture << " (../shared/data is absent)";
  MainWindow w;
  bool finished = false;
  ASSERT_NO_FATAL_FAILURE(open_at_8x(w, capture, gpu::TextureBackend::kOff, finished));
  ASSERT_TRUE(wait_for([&] { return finished || !w.last_error().isEmpty(); }, 120'000));
  ASSERT_TRUE(w.last_error().isEmpty()) << w.last_error().toStdString();
  wait_for([] { return false; }, 300);
  VelodynePcapSource source(capture);
  EXPECT_EQ(w.scene()->counts().sweep_points, source.read(source.size() - 1).lidar.points.size());
  EXPECT_EQ(w.shown_voxels(), 0U);  // no pose: nothing registered
  EXPECT_EQ(w.cameras()->message(), QStringLiteral("This log has no cameras"));
  EXPECT_EQ(w.telemetry()->value(QStringLiteral("Lat / lon")), QStringLiteral("no navigation data"));
  const QImage view = w.view()->grabFramebuffer();
  w.grab().save(QString::fromStdString((kOut / "pcap-end.png").string()));
  double lit = 0;  // sweep points: anything but the blue-grey background
  for (int y = 0; y < view.height(); ++y) {
    for (int x = 0; x < view.width(); ++x) lit += is_background(view.pixel(x, y)) ? 0.0 : 1.0;
  }
  EXPECT_GT(lit / (view.width() * view.height()), 0.01);
}

TEST(GuiPlayback, AFolderThatIsNoLogIsRefusedAndWhatWasOpenStays) {
  const fs::path log = kOut / "sim-recording-short";
  ASSERT_NO_FATAL_FAILURE(record_sim(log, 1));
  MainWindow w;
  bool finished = false;
  ASSERT_NO_FATAL_FAILURE(open_at_8x(w, log, gpu::TextureBackend::kOff, finished));
  ASSERT_TRUE(wait_for([&] { return finished; }, 120'000));
  PlaybackSession* const open = w.session();
  ASSERT_NE(open, nullptr);
  const QString name = open->info().name;
  const std::size_t voxels = w.shown_voxels();
  EXPECT_GT(voxels, 0U);
  const fs::path empty = kOut / "not-a-log";
  fs::create_directories(empty);
  EXPECT_FALSE(w.open_log(QString::fromStdString(empty.string())));
  EXPECT_NE(w.last_error().indexOf(QStringLiteral("is not a log")), -1) << w.last_error().toStdString();
  // A file named like a capture fails on the pipeline thread, where it is indexed.
  const fs::path junk = kOut / "junk.pcap";
  { std::FILE* f = std::fopen(junk.c_str(), "wb"); std::fputs("not a capture", f); std::fclose(f); }
  const QString before = w.last_error();
  EXPECT_TRUE(w.open_log(QString::fromStdString(junk.string())));
  ASSERT_TRUE(wait_for([&] { return w.last_error() != before; }, 30'000));
  EXPECT_NE(w.last_error().indexOf(QStringLiteral("junk.pcap")), -1) << w.last_error().toStdString();
  // A map from a future schema version: refused with the reason.
  const fs::path future = kOut / "future.terrain";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(future.string() + suffix);
  { MapStore(future, MapOpen::kWrite).begin_session("gui test"); }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(future.c_str(), &db), SQLITE_OK);
    sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  EXPECT_TRUE(w.open_log(QString::fromStdString(future.string())));
  ASSERT_TRUE(wait_for([&] { return w.last_error().contains(QStringLiteral("newer than this Terrascope reads")); }, 30'000))
      << w.last_error().toStdString();
  EXPECT_EQ(w.session(), open);  // the recording is still what is open, as it was
  EXPECT_EQ(w.session()->info().name, name);
  EXPECT_EQ(w.shown_voxels(), voxels);
}

// Live: the embedded default's simulated robot on loopback, driven by key presses.
// The command line and the application answer "what is this path" alike (the source registry):
// a simulator recording (a KITTI raw drive), its pcap, a link recording made from that pcap and
// a map built from the recording each open as the kind they were made as, in both — and a map is
// refused by `build`, which reads logs.
TEST(GuiPlayback, TheCliAndTheApplicationChooseTheSameSourceForEachKindOfInput) {
  const fs::path dir = kOut / "kinds";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path rec = dir / "rec", pcap = dir / "rec.pcap", link = dir / "linkrec", map = dir / "rec.terrain";
  {
    const std::string cmd = std::string(TERRASCOPE_SIM) + " record --seconds 1.5 --camera-rate 1 --out '" + rec.string() +
                            "' --pcap '" + pcap.string() + "' > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  {  // What the link would have recorded of that drive's LiDAR and position packets.
    RobotProfile profile;
    profile.rig_imu = *KittiRawReader(rec, KittiReaderOptions{.load_images = false}).rig();
    LinkRecorder recorder(link, profile);
    PcapReader reader(pcap);
    while (const auto d = reader.next()) recorder.datagram(d->dst_port, d->capture_ns, d->payload);
    recorder.close();
  }
  {
    const std::string cmd = std::string(TERRASCOPE_CLI) + " build '" + rec.string() + "' --map '" + map.string() +
                            "' --texture off -q > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  const std::vector<std::pair<fs::path, InputKind>> inputs = {{rec, InputKind::kKittiRaw},
                                                              {pcap, InputKind::kVelodyneCapture},
                                                              {link, InputKind::kLinkRecording},
                                                              {map, InputKind::kMap}};
  for (const auto& [path, made_as] : inputs) {
    const std::string name(input_kind_info(made_as).name);
    // The CLI says which source it opened, and maps the log.
    const fs::path out = dir / ("out-" + path.filename().string());
    const std::string cmd = std::string(TERRASCOPE_CLI) + " build '" + path.string() + "' --out '" + out.string() +
                            "' --texture off 2>&1";
    std::string said;
    FILE* pipe = ::popen(cmd.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    char line[1024];
    while (std::fgets(line, sizeof line, pipe) != nullptr) said += line;
    const int rc = ::pclose(pipe);
    if (made_as == InputKind::kMap) {
      EXPECT_NE(rc, 0) << said;
      EXPECT_NE(said.find("a map file, not a log"), std::string::npos) << said;
    } else {
      EXPECT_EQ(rc, 0) << said;
      EXPECT_NE(said.find("input: " + path.string() + " (" + name + ")"), std::string::npos) << said;
      EXPECT_TRUE(fs::exists(out / "voxels.ply")) << said;
    }
    // The application opens the same kind, and shows it.
    MainWindow w;
    w.quiet_errors = true;
    bool opened = false;
    QObject::connect(&w, &MainWindow::session_opened, [&opened] { opened = true; });
    ASSERT_TRUE(w.open_log(QString::fromStdString(path.string()), {.texture = gpu::TextureBackend::kOff, .speed = 8.0}));
    ASSERT_TRUE(wait_for([&] { return opened || !w.last_error().isEmpty(); }, 120'000)) << path;
    EXPECT_TRUE(w.last_error().isEmpty()) << w.last_error().toStdString();
    ASSERT_TRUE(w.input_kind().has_value()) << path;
    EXPECT_EQ(*w.input_kind(), made_as) << path << ": the application opened it as " << input_kind_info(*w.input_kind()).name;
  }
}

// A killed run's session maps (NAME-PID.terrain and its -wal / -shm) are removed when the next
// window opens; those of a running process (this one) stay.
TEST(GuiPlayback, SessionMapsThatAKilledRunLeftAreRemovedAtTheNextStart) {
  const fs::path dir = MainWindow::sessions_folder();
  fs::create_directories(dir);
  // A PID above the kernel's limit (4194304) names no process.
  const fs::path orphan = dir / "drive-99999999.terrain", mine = dir / ("drive-" + std::to_string(::getpid()) + ".terrain");
  const fs::path other = dir / "notes.txt";
  for (const fs::path& p : {orphan, fs::path(orphan.string() + "-wal"), fs::path(orphan.string() + "-shm"), mine, other}) {
    std::ofstream(p) << "x";
  }
  { MainWindow w; }
  EXPECT_FALSE(fs::exists(orphan));
  EXPECT_FALSE(fs::exists(orphan.string() + "-wal"));
  EXPECT_FALSE(fs::exists(orphan.string() + "-shm"));
  EXPECT_TRUE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(other));
  fs::remove(mine);
  fs::remove(other);
}

// The speed box shows the speed asked for (it showed 1× after --speed 8: the session set its
// speed on the pipeline thread, after the window had read it), for a log and a map file alike.
TEST(GuiPlayback, TheSpeedBoxShowsTheSpeedAskedFor) {
  const fs::path log = kOut / "speed-rec";
  ASSERT_NO_FATAL_FAILURE(record_sim(log, 1.0));
  const fs::path map = kOut / "speed.terrain";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(map.string() + suffix);
  const std::string cmd = std::string(TERRASCOPE_CLI) + " build '" + log.string() + "' --map '" + map.string() +
                          "' --texture off -q > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (const auto& [path, speed] : {std::pair{log, 8.0}, std::pair{map, 4.0}}) {
    MainWindow w;
    w.quiet_errors = true;
    bool opened = false;
    QObject::connect(&w, &MainWindow::session_opened, [&opened] { opened = true; });
    ASSERT_TRUE(w.open_log(QString::fromStdString(path.string()), {.texture = gpu::TextureBackend::kOff, .speed = speed}));
    ASSERT_TRUE(wait_for([&] { return opened; }, 60'000)) << path;
    EXPECT_EQ(w.shown_speed(), speed) << path;
    EXPECT_EQ(w.session()->speed(), speed) << path;
  }
}

// Playback that cannot keep the speed asked for is said in the status bar. A machine too slow for
// 8× is shown with a session clock that runs 20 times faster than the wall clock: keeping 8× of
// it would mean mapping 160 s of drive a second, which no pipeline does. Pausing takes the word
// away (a paused playback keeps no pace).
TEST(GuiPlayback, TheStatusBarSaysWhenPlaybackCannotKeepTheSpeed) {
  MainWindow w;
  w.quiet_errors = true;
  w.show();
  w.session_clock_ns = [] { return PlaybackPacer::steady_now_ns() * 20; };
  bool opened = false;
  QObject::connect(&w, &MainWindow::session_opened, [&opened] { opened = true; });
  w.open_simulator(20.0, {.texture = gpu::TextureBackend::kOff, .speed = 8.0});
  ASSERT_TRUE(wait_for([&] { return opened || !w.last_error().isEmpty(); }, 60'000)) << "no session";
  ASSERT_TRUE(opened) << w.last_error().toStdString();
  EXPECT_TRUE(w.shown_pace_warning().isEmpty());  // not before a second of playing
  ASSERT_TRUE(wait_for([&] { return !w.shown_pace_warning().isEmpty(); }, 60'000)) << "no word of the shortfall";
  EXPECT_TRUE(w.shown_pace_warning().contains(QStringLiteral("cannot keep the 8× asked for")))
      << w.shown_pace_warning().toStdString();
  w.set_playing(false);
  EXPECT_TRUE(wait_for([&] { return w.shown_pace_warning().isEmpty(); }, 5'000)) << w.shown_pace_warning().toStdString();
}

// Connects the window to the robot of `o` and waits for its live session (60 s at most).
::testing::AssertionResult go_live(MainWindow& w, const RobotConnectionOptions& o) {
  bool opened = false;
  const QMetaObject::Connection c = QObject::connect(&w, &MainWindow::session_opened, &w, [&] { opened = true; });
  const bool connected = w.connect_robot(o);
  if (connected) wait_for([&] { return opened || !w.last_error().isEmpty(); }, 60'000);
  QObject::disconnect(c);
  if (opened) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "no live session: " << w.last_error().toStdString();
}

// The window's thread frozen for 3 s while W is held (a hung UI, as the attack on the command
// path): the command sender hears no heartbeat and sends nothing, the robot's dead man stops it;
// when the window comes back, W still held, it drives again.
TEST(GuiPlayback, AFrozenWindowStopsTheRobotByItsDeadMan) {
  MainWindow w;
  w.quiet_errors = true;
  w.show();
  RobotConnectionOptions o;
  o.simulated = true;
  o.sim_camera_rate_hz = 0.0;
  o.ports = {.lidar = 21910, .position = 21911, .nav = 21912, .stream = 21913, .command = 21914};
  ASSERT_TRUE(go_live(w, o));
  QKeyEvent press(QEvent::KeyPress, Qt::Key_W, Qt::NoModifier);
  QApplication::sendEvent(&w, &press);
  auto stats = [&] { return *w.connection()->robot_stats(); };
  ASSERT_TRUE(wait_for([&] { return stats().speed_mps > 1.0; }, 20'000)) << "W did not drive it";
  const std::size_t stops_before = stats().dead_man_stops;
  std::this_thread::sleep_for(std::chrono::seconds(3));  // the UI thread hangs: no events, no timers
  const sim::SimRobotStats frozen = stats();
  EXPECT_EQ(frozen.dead_man_stops, stops_before + 1) << "the robot drove on while the window was frozen";
  EXPECT_GE(frozen.last_stop_delay_ms, 500.0);
  // The robot says so too (its status frames come on the link's thread, which did not freeze).
  // How far it has braked by now is the simulated vehicle's, not asserted.
  const auto status = w.connection()->link()->robot_status();
  ASSERT_TRUE(status.has_value());
  EXPECT_FALSE(status->first.driving);
  EXPECT_GT(w.connection()->commands()->counts().held_ui_silent, 20U);
  std::printf("frozen window: the robot stopped %.0f ms after the last command it took; %zu periods held\n",
              frozen.last_stop_delay_ms, w.connection()->commands()->counts().held_ui_silent);
  EXPECT_TRUE(wait_for([&] { return stats().speed_mps > 1.0; }, 20'000)) << "it did not drive again with W held";
}

TEST(GuiPlayback, TheSimulatedRobotDrivesByKeysAndStopsOnTheEmergencyStop) {
  MainWindow w;
  w.quiet_errors = true;
  w.show();
  RobotConnectionOptions o;
  o.simulated = true;
  o.ports = {.lidar = 21900, .position = 21901, .nav = 21902, .stream = 21903, .command = 21904};
  ASSERT_TRUE(go_live(w, o));
  ASSERT_TRUE(w.session()->info().live);
  ASSERT_NE(w.connection()->commands(), nullptr);
  auto key = [&](int k, QEvent::Type type) {
    QKeyEvent e(type, k, Qt::NoModifier);
    QApplication::sendEvent(&w, &e);
  };
  auto speed = [&] { return w.connection()->robot_stats()->speed_mps; };
  const fs::path recording = kOut / "live-recording";
  fs::remove_all(recording);
  const std::size_t batches_before = w.connection()->link()->health().batches;
  ASSERT_TRUE(w.link_panel()->start_recording(QString::fromStdString(recording.string())));
  // It stands until driven.
  wait_for([] { return false; }, 1'000);
  EXPECT_LT(speed(), 0.05);
  key(Qt::Key_W, QEvent::KeyPress);
  ASSERT_TRUE(wait_for([&] { return speed() > 1.0; }, 20'000)) << "W did not drive it: " << speed() << " m/s";
  EXPECT_FLOAT_EQ(w.connection()->commands()->last().linear_mps, LinkPanel::kDriveSpeedMps);
  key(Qt::Key_Escape, QEvent::KeyPress);  // the emergency stop, W still held
  EXPECT_TRUE(w.link_panel()->emergency_stop());
  ASSERT_TRUE(wait_for([&] { return speed() < 0.05; }, 20'000)) << "still " << speed() << " m/s";
  wait_for([] { return false; }, 1'000);  // stopped it stays, though W is held
  EXPECT_LT(speed(), 0.05);
  EXPECT_TRUE(w.connection()->commands()->last().emergency_stop);
  key(Qt::Key_W, QEvent::KeyRelease);
  const sim::SimRobotStats s = *w.connection()->robot_stats();
  EXPECT_GT(s.commands.accepted, 20U);
  EXPECT_EQ(s.commands.forged + s.commands.replayed + s.commands.stale + s.commands.out_of_order, 0U);
  const LinkHealth h = w.connection()->link()->health();
  EXPECT_GT(h.lidar.received, 1000U);
  EXPECT_EQ(h.lidar.lost, 0U);
  EXPECT_TRUE(h.stream_connected);
  EXPECT_GT(w.shown_voxels(), 10'000U);
  EXPECT_NE(w.link_panel()->text().indexOf(QStringLiteral("LiDAR")), -1);
  // The robot's own status over the link says the same as the robot.
  ASSERT_TRUE(wait_for([&] { return w.connection()->link()->robot_status().has_value(); }, 5'000));
  const RobotStatus reported = w.connection()->link()->robot_status()->first;
  EXPECT_TRUE(reported.emergency_stopped);
  EXPECT_GT(reported.accepted, 20U);
  EXPECT_EQ(reported.refused(), 0U);
  EXPECT_NE(w.link_panel()->text().indexOf(QStringLiteral("EMERGENCY STOPPED")), -1);
  // The dock says the robot acknowledged the stop (its status, after the press), and that the
  // robot it drives is the one whose handshake proved the key.
  EXPECT_TRUE(wait_for([&] { return w.link_panel()->text().contains(QStringLiteral("acknowledged by the robot")) &&
                                    !w.link_panel()->text().contains(QStringLiteral("not yet")); }, 5'000))
      << w.link_panel()->text().toStdString();
  EXPECT_TRUE(w.link_panel()->text().contains(QStringLiteral("authenticated</span>: robot \"terrascope-sim\"")))
      << w.link_panel()->text().toStdString();
  w.grab().save(QString::fromStdString((kOut / "gui-live.png").string()));
  // What was recorded plays as a log: the batches that came while recording (a sweep or two
  // either side: a recording starts and ends mid-rotation, and the counts are read a moment apart).
  w.link_panel()->stop_recording();
  const std::size_t recorded = w.connection()->link()->health().batches - batches_before;
  LinkRecordingSource played(recording);
  EXPECT_NEAR(static_cast<double>(played.size()), static_cast<double>(recorded), 3.0);
  EXPECT_EQ(played.rig()->cameras.size(), 3U);
}

}  // namespace
}  // namespace terrascope::ui

int main(int argc, char** argv) {
  QStandardPaths::setTestModeEnabled(true);  // settings and caches of the test, not the user's
  terrascope::ui::VtkViewWidget::set_default_surface_format();
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
