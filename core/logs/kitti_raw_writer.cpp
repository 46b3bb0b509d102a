#include "core/logs/kitti_raw_writer.hpp"

#include <cstdio>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "core/base/error.hpp"
#include "core/logs/kitti_calibration.hpp"
#include "core/base/timestamp.hpp"

namespace terrascope {
namespace fs = std::filesystem;
namespace {

std::string frame_name(std::size_t id, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%010zu%s", id, ext);
  return buf;
}

template <typename T>
void write_binary(const fs::path& path, const std::vector<T>& values) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(T)));
  if (!out.flush()) throw IoError(path.string() + ": write failed (disk full?)");
}

}  // namespace

std::string format_oxts_line(const NavSample& n) {
  char buf[512];
  // lat lon alt roll pitch yaw vn ve vf vl vu ax ay az af al au wx wy wz wf wl wu pos_acc vel_acc
  // navstat numsats posmode velmode orimode
  std::snprintf(buf, sizeof buf,
                "%.12f %.12f %.6f %.9f %.9f %.9f %.6f %.6f 0 0 %.6f 0 0 0 0 0 0 0 0 0 0 0 0 %.6f 0 4 %d %d %d 0",
                n.lat_deg, n.lon_deg, n.alt_m, n.roll_rad, n.pitch_rad, n.yaw_rad, n.vel_north_mps, n.vel_east_mps,
                n.vel_up_mps, n.pos_accuracy_m, n.num_satellites, n.position_mode, n.position_mode);
  return buf;
}

KittiRawWriter::KittiRawWriter(const fs::path& dir, const RigCalibration& rig) : dir_(dir) {
  std::error_code ec;
  // A second run into the same folder would mix its files with the first's (and keep the first
  // run's extra frames): refuse, and touch nothing.
  if (fs::exists(dir_, ec) && !fs::is_empty(dir_, ec)) {
    throw IoError(dir_.string() + ": exists and is not empty; record into a new folder (nothing was written)");
  }
  fs::create_directories(dir_ / "velodyne_points" / "data", ec);
  fs::create_directories(dir_ / "oxts" / "data", ec);
  for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
    fs::create_directories(dir_ / ("image_0" + std::to_string(c)) / "data", ec);
  }
  if (ec) throw IoError(dir_.string() + ": cannot create the recording folders (" + ec.message() + ")");
  write_kitti_calibration(dir_, rig);
  images_per_camera_.assign(rig.cameras.size(), 0);
  image_stamps_.resize(rig.cameras.size());
}

std::ofstream& KittiRawWriter::stream(std::ofstream& s, const fs::path& path) {
  if (!s.is_open()) s.open(path, std::ios::trunc);
  if (!s) throw IoError(path.string() + ": cannot write");
  return s;
}

void KittiRawWriter::check(const std::ofstream& s, const fs::path& path) const {
  if (!s) throw IoError(path.string() + ": write failed (disk full?)");
}

void KittiRawWriter::write_sweep(const LidarSweep& sweep, std::span<const std::uint32_t> labels) {
  const fs::path data = dir_ / "velodyne_points" / "data";
  write_binary(data / frame_name(sweeps_, ".bin"), sweep.points);
  std::vector<std::int32_t> dt(sweep.points.size(), 0);
  for (const FiringSpan& f : sweep.firings) {
    for (std::uint32_t p = f.begin; p < f.end && p < dt.size(); ++p)
      dt[p] = static_cast<std::int32_t>(f.stamp_ns - sweep.stamp_ns);
  }
  write_binary(data / frame_name(sweeps_, ".time"), dt);
  if (!labels.empty())
    write_binary(data / frame_name(sweeps_, ".label"), std::vector<std::uint32_t>(labels.begin(), labels.end()));

  const std::int64_t start = sweep.firings.empty() ? sweep.stamp_ns : sweep.firings.front().stamp_ns;
  const std::int64_t end = sweep.firings.empty() ? sweep.stamp_ns : sweep.firings.back().stamp_ns;
  const fs::path velo = dir_ / "velodyne_points";
  stream(velo_stamps_, velo / "timestamps.txt") << format_timestamp(sweep.stamp_ns) << '\n' << std::flush;
  stream(velo_start_, velo / "timestamps_start.txt") << format_timestamp(start) << '\n' << std::flush;
  stream(velo_end_, velo / "timestamps_end.txt") << format_timestamp(end) << '\n' << std::flush;
  check(velo_end_, velo / "timestamps_end.txt");
  ++sweeps_;
}

void KittiRawWriter::write_image(const CameraImage& image) {
  const auto c = static_cast<std::size_t>(image.camera_index);
  if (c >= image_stamps_.size()) throw ConfigError("recording: image of unknown camera " + std::to_string(c));
  const fs::path cam = dir_ / ("image_0" + std::to_string(c));
  const fs::path png = cam / "data" / frame_name(images_per_camera_[c], ".png");
  if (!cv::imwrite(png.string(), image.bgr)) throw IoError(png.string() + ": cannot write image");
  stream(image_stamps_[c], cam / "timestamps.txt") << format_timestamp(image.stamp_ns) << '\n' << std::flush;
  check(image_stamps_[c], cam / "timestamps.txt");
  ++images_per_camera_[c];
  ++images_;
}

void KittiRawWriter::write_nav(const NavSample& nav) {
  const fs::path oxts = dir_ / "oxts";
  const fs::path file = oxts / "data" / frame_name(nav_, ".txt");
  std::ofstream out(file, std::ios::trunc);
  out << format_oxts_line(nav) << '\n';
  if (!out.flush()) throw IoError(file.string() + ": write failed (disk full?)");
  stream(oxts_stamps_, oxts / "timestamps.txt") << format_timestamp(nav.stamp_ns) << '\n' << std::flush;
  check(oxts_stamps_, oxts / "timestamps.txt");
  ++nav_;
}

}  // namespace terrascope
