#include "core/logs/kitti_raw_reader.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

#include "core/sensors/camera_image_decode.hpp"

#include "core/logs/kitti_calibration.hpp"
#include "core/logs/kitti_oxts.hpp"
#include "core/base/timestamp.hpp"

namespace terrascope {
namespace fs = std::filesystem;
namespace {

static_assert(sizeof(LidarPoint) == 16, "LidarPoint must match KITTI's 16-byte record");
static_assert(std::endian::native == std::endian::little, "KITTI .bin files are little-endian");

// One value per line of a timestamps file; a line that does not parse is a counted warning.
std::vector<std::optional<std::int64_t>> read_timestamps(const fs::path& path, Diagnostics& diag) {
  std::ifstream in(path);
  if (!in) throw IoError(path.string() + ": cannot open timestamps file");
  std::vector<std::optional<std::int64_t>> stamps;
  std::string line;
  while (std::getline(in, line)) {
    auto t = parse_timestamp_ns(line);
    if (!t) {
      diag.warn(WarningKind::kBadRecord,
                path.string() + ":" + std::to_string(stamps.size() + 1) + ": not a timestamp: '" + line + "'");
    }
    stamps.push_back(t);
  }
  return stamps;
}

std::optional<std::int64_t> stamp_of(const std::vector<std::optional<std::int64_t>>& stamps, int id) {
  const auto i = static_cast<std::size_t>(id);
  return i < stamps.size() ? stamps[i] : std::nullopt;
}

// The frame number of "0000000042.bin" etc., or nothing for other names.
std::optional<int> frame_id_of(const fs::path& p) {
  const std::string stem = p.stem().string();
  int id = 0;
  const auto [end, ec] = std::from_chars(stem.data(), stem.data() + stem.size(), id);
  if (stem.empty() || ec != std::errc{} || end != stem.data() + stem.size() || id < 0) return std::nullopt;
  return id;
}

std::string frame_file(int id, const char* ext) {
  std::string s = std::to_string(id);
  return std::string(10 - std::min<std::size_t>(10, s.size()), '0') + s + ext;
}

}  // namespace

KittiRawReader::KittiRawReader(const fs::path& drive_dir, KittiReaderOptions options)
    : drive_dir_(fs::absolute(drive_dir).lexically_normal()), options_(options) {
  if (drive_dir_.filename().empty()) drive_dir_ = drive_dir_.parent_path();
  if (!fs::is_directory(drive_dir_)) throw IoError(drive_dir_.string() + ": not a directory");
  if (!fs::is_directory(drive_dir_ / "velodyne_points" / "data")) {
    throw IoError(drive_dir_.string() + ": not a KITTI raw drive (no velodyne_points/data folder)");
  }
  try {
    index_frames();
    find_cameras();
    std::vector<int> ids;
    for (const Camera& c : cameras_) ids.push_back(c.kitti_id);
    // KITTI keeps the calibration in the date folder above the drive; our recordings keep it
    // in the drive folder itself.
    const fs::path calib_dir =
        fs::exists(drive_dir_ / "calib_cam_to_cam.txt") ? drive_dir_ : drive_dir_.parent_path();
    rig_ = std::make_shared<const RigCalibration>(read_kitti_calibration(calib_dir, ids));
    load_oxts();
  } catch (const fs::filesystem_error& e) {
    // An unreadable folder (permissions, a vanished mount) is bad input like any other.
    throw IoError(e.path1().string() + ": " + e.code().message());
  }
}

void KittiRawReader::index_frames() {
  const fs::path velo = drive_dir_ / "velodyne_points";
  std::vector<int> ids;
  for (const auto& entry : fs::directory_iterator(velo / "data")) {
    if (entry.path().extension() != ".bin") continue;
    if (auto id = frame_id_of(entry.path())) ids.push_back(*id);
  }
  std::sort(ids.begin(), ids.end());
  if (ids.empty()) throw ParseError((velo / "data").string() + ": no .bin sweeps");

  const auto stamps = read_timestamps(velo / "timestamps.txt", diagnostics_);
  std::vector<std::optional<std::int64_t>> starts;
  std::vector<std::optional<std::int64_t>> ends;
  if (fs::exists(velo / "timestamps_start.txt")) starts = read_timestamps(velo / "timestamps_start.txt", diagnostics_);
  if (fs::exists(velo / "timestamps_end.txt")) ends = read_timestamps(velo / "timestamps_end.txt", diagnostics_);

  const std::string where = (velo / "timestamps.txt").string();
  for (const int id : ids) {
    const auto t = stamp_of(stamps, id);
    if (!t) {
      diagnostics_.warn(WarningKind::kBadRecord,
                        where + ":" + std::to_string(std::int64_t{id} + 1) + ": no timestamp for sweep " + frame_file(id, ".bin"));
      continue;
    }
    if (!frames_.empty() && *t <= frames_.back().stamp_ns) {
      diagnostics_.warn(WarningKind::kNonMonotonicTime,
                        where + ":" + std::to_string(std::int64_t{id} + 1) + ": time does not increase; sweep " +
                            frame_file(id, ".bin") + " dropped");
      continue;
    }
    // A sweep lasts one rotation (~0.1 s); without start/end files assume it is centred.
    const std::int64_t start = stamp_of(starts, id).value_or(*t - 50'000'000);
    const std::int64_t end = stamp_of(ends, id).value_or(*t + 50'000'000);
    frames_.push_back({id, *t, std::min(start, *t), std::max(end, *t)});
  }
  if (frames_.empty()) throw ParseError(where + ": no sweep has a usable timestamp");
}

void KittiRawReader::find_cameras() {
  for (int id = 0; id <= 3; ++id) {
    const fs::path dir = drive_dir_ / ("image_0" + std::to_string(id));
    if (!fs::is_directory(dir / "data")) continue;
    Camera cam{id, {}};
    if (fs::exists(dir / "timestamps.txt")) {
      const auto stamps = read_timestamps(dir / "timestamps.txt", diagnostics_);
      for (std::size_t k = 0; k < stamps.size(); ++k) {
        if (stamps[k]) cam.by_time.emplace_back(*stamps[k], static_cast<int>(k));
      }
      std::sort(cam.by_time.begin(), cam.by_time.end());
    } else {
      diagnostics_.warn(WarningKind::kMissingFile,
                        (dir / "timestamps.txt").string() + ": missing; images take their sweep's time");
    }
    cameras_.push_back(std::move(cam));
  }
}

void KittiRawReader::load_oxts() {
  const fs::path dir = drive_dir_ / "oxts";
  if (!fs::is_directory(dir / "data")) {
    diagnostics_.warn(WarningKind::kMissingFile, (dir / "data").string() + ": missing; sweeps have no pose");
    return;
  }
  const auto stamps = read_timestamps(dir / "timestamps.txt", diagnostics_);
  std::vector<int> ids;
  for (const auto& entry : fs::directory_iterator(dir / "data")) {
    if (entry.path().extension() != ".txt") continue;
    if (auto id = frame_id_of(entry.path())) ids.push_back(*id);
  }
  std::sort(ids.begin(), ids.end());
  for (const int id : ids) {
    const fs::path file = dir / "data" / frame_file(id, ".txt");
    const auto t = stamp_of(stamps, id);
    if (!t) {
      diagnostics_.warn(WarningKind::kBadRecord, file.string() + ": no timestamp in oxts/timestamps.txt; skipped");
      continue;
    }
    std::ifstream in(file);
    std::string line;
    if (!in || !std::getline(in, line)) {
      diagnostics_.warn(WarningKind::kBadRecord, file.string() + ":1: empty or unreadable; skipped");
      continue;
    }
    try {
      const OxtsRecord r = parse_oxts_line(line, file.string() + ":1");
      if (!nav_.empty() && *t <= nav_.back().stamp_ns) {
        diagnostics_.warn(WarningKind::kNonMonotonicTime,
                          (dir / "timestamps.txt").string() + ":" + std::to_string(std::int64_t{id} + 1) +
                              ": time does not increase; OXTS record skipped");
        continue;
      }
      nav_.push_back(to_nav_sample(r, *t));
    } catch (const ParseError& e) {
      diagnostics_.warn(WarningKind::kBadRecord, std::string(e.what()) + "; skipped");
    }
  }
}

std::optional<std::size_t> KittiRawReader::index_at(std::int64_t t_ns) const {
  if (frames_.empty()) return std::nullopt;
  const auto it = std::upper_bound(frames_.begin(), frames_.end(), t_ns,
                                   [](std::int64_t t, const Frame& f) { return t < f.stamp_ns; });
  if (it == frames_.begin()) return 0;
  return static_cast<std::size_t>(it - frames_.begin()) - 1;
}

std::vector<FiringSpan> KittiRawReader::firings_of(std::size_t i, std::size_t point_count) {
  const Frame& f = frames_.at(i);
  const std::vector<FiringSpan> whole{{f.stamp_ns, 0, static_cast<std::uint32_t>(point_count)}};
  // KITTI's synced sweeps are motion-compensated to the sweep's time: one firing, one pose.
  // Our recordings keep each point's time (int32 ns from the sweep time) in a .time file.
  fs::path time_path = bin_path(i);
  time_path.replace_extension(".time");
  if (!fs::exists(time_path)) return whole;
  std::ifstream in(time_path, std::ios::binary);
  std::vector<std::int32_t> dt(point_count);
  in.read(reinterpret_cast<char*>(dt.data()), static_cast<std::streamsize>(dt.size() * sizeof(std::int32_t)));
  if (!in || in.peek() != std::char_traits<char>::eof()) {
    diagnostics_.warn(WarningKind::kBadRecord, time_path.string() + ": does not hold one time per point of " +
                                                   bin_path(i).filename().string() + "; one pose per sweep used");
    return whole;
  }
  std::vector<FiringSpan> firings;
  for (std::size_t p = 0; p < dt.size(); ++p) {
    const std::int64_t t = f.stamp_ns + dt[p];
    if (firings.empty() || firings.back().stamp_ns != t) {
      firings.push_back({t, static_cast<std::uint32_t>(p), static_cast<std::uint32_t>(p)});
    }
    firings.back().end = static_cast<std::uint32_t>(p + 1);
  }
  return firings;
}

std::optional<std::vector<std::uint32_t>> KittiRawReader::labels(std::size_t i) const {
  fs::path path = bin_path(i);
  path.replace_extension(".label");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return std::nullopt;
  std::vector<std::uint32_t> out(static_cast<std::size_t>(in.tellg()) / sizeof(std::uint32_t));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size() * sizeof(std::uint32_t)));
  return out;
}

fs::path KittiRawReader::bin_path(std::size_t i) const {
  return drive_dir_ / "velodyne_points" / "data" / frame_file(frames_.at(i).id, ".bin");
}

std::vector<LidarPoint> KittiRawReader::read_velodyne_bin(const fs::path& path, Diagnostics& diag) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw IoError(path.string() + ": cannot open");
  const auto size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  std::vector<char> bytes(size);
  if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) throw IoError(path.string() + ": read error");
  return parse_velodyne_bin(std::as_bytes(std::span(bytes)), path.string(), diag);
}

std::vector<LidarPoint> parse_velodyne_bin(std::span<const std::byte> bytes, const std::string& name,
                                           Diagnostics& diag) {
  const std::size_t count = bytes.size() / sizeof(LidarPoint);
  if (bytes.size() % sizeof(LidarPoint) != 0) {
    diag.warn(WarningKind::kBadRecord, name + ": size " + std::to_string(bytes.size()) +
                                           " is not a multiple of 16; the partial record at offset " +
                                           std::to_string(count * sizeof(LidarPoint)) + " is ignored");
  }
  std::vector<LidarPoint> points(count);
  if (count > 0) std::memcpy(points.data(), bytes.data(), count * sizeof(LidarPoint));
  // Drop non-finite points, keeping the order of the rest.
  std::size_t kept = 0;
  std::size_t bad = 0;
  std::size_t first_bad = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const LidarPoint& p = points[i];
    if (std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.z_m) && std::isfinite(p.intensity)) {
      points[kept++] = p;
    } else if (bad++ == 0) {
      first_bad = i;
    }
  }
  if (bad > 0) {
    diag.warn(WarningKind::kNonFinitePoint, name + ": " + std::to_string(bad) +
                                                " non-finite point(s) dropped, the first at offset " +
                                                std::to_string(first_bad * sizeof(LidarPoint)));
    points.resize(kept);
  }
  return points;
}

// The image file decoded when it is an image of the camera's calibrated size; otherwise nothing,
// with a warning naming the file (kMissingFile when it is not there, kUnusableImage when it is not
// such an image). A file larger than the camera's pixels could need in any format is refused
// unread.
cv::Mat KittiRawReader::read_camera_image(const fs::path& path, const CameraCalibration& camera) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) {
    diagnostics_.warn(WarningKind::kMissingFile, path.string() + ": missing (" + ec.message() + ")");
    return {};
  }
  const std::uintmax_t most = 4U * static_cast<std::uintmax_t>(kMaxCameraPixels) + (1U << 20);
  std::string why = "it is " + std::to_string(size) + " bytes, more than any image of the camera's size";
  cv::Mat bgr;
  if (size <= most) {
    std::vector<std::byte> bytes(static_cast<std::size_t>(size));
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!in) {
      why = "it could not be read";
    } else {
      bgr = decode_camera_image(bytes, camera, ImageFormats::kJpegOrPng, why);
    }
  }
  if (bgr.empty()) {
    diagnostics_.warn(WarningKind::kUnusableImage, path.string() + ": not an image of camera " + camera.name + " (" +
                                                   std::to_string(camera.width_px) + " × " +
                                                   std::to_string(camera.height_px) + " px): " + why + "; skipped");
  }
  return bgr;
}

SensorBatch KittiRawReader::read(std::size_t i) {
  const Frame& f = frames_.at(i);
  SensorBatch batch;
  batch.index = i;
  batch.stamp_ns = f.stamp_ns;
  batch.rig = rig_;
  batch.lidar.stamp_ns = f.stamp_ns;
  batch.lidar.points = read_velodyne_bin(bin_path(i), diagnostics_);
  batch.lidar.firings = firings_of(i, batch.lidar.points.size());

  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    const Camera& cam = cameras_[c];
    // Images by their own time: those taken during the sweep (KITTI's synced image i falls in
    // sweep i; a recording's cameras run at their own rate). Without timestamps, by frame id.
    std::vector<std::pair<std::int64_t, int>> shots;
    if (cam.by_time.empty()) {
      shots.emplace_back(f.stamp_ns, f.id);
    } else {
      // Sweeps partition time: sweep i owns [its start, the next sweep's start); the last one
      // owns what follows it.
      const std::int64_t window_end = i + 1 < frames_.size() ? frames_[i + 1].start_ns : INT64_MAX;
      auto it = std::lower_bound(cam.by_time.begin(), cam.by_time.end(), std::pair{f.start_ns, INT_MIN});
      for (; it != cam.by_time.end() && it->first < window_end; ++it) shots.push_back(*it);
    }
    for (const auto& [stamp, id] : shots) {
      CameraImage img;
      img.camera_index = static_cast<int>(c);
      img.stamp_ns = stamp;
      if (options_.load_images) {
        const fs::path png = drive_dir_ / ("image_0" + std::to_string(cam.kitti_id)) / "data" / frame_file(id, ".png");
        img.bgr = read_camera_image(png, rig_->cameras.at(c));
        if (img.bgr.empty()) continue;
      }
      batch.images.push_back(std::move(img));
    }
  }

  // The navigation samples covering the sweep, plus one on each side for interpolation.
  auto lo = std::lower_bound(nav_.begin(), nav_.end(), f.start_ns,
                             [](const NavSample& n, std::int64_t t) { return n.stamp_ns < t; });
  auto hi = std::upper_bound(nav_.begin(), nav_.end(), f.end_ns,
                             [](std::int64_t t, const NavSample& n) { return t < n.stamp_ns; });
  if (lo != nav_.begin()) --lo;
  if (hi != nav_.end()) ++hi;
  batch.nav.assign(lo, hi);
  return batch;
}

}  // namespace terrascope
