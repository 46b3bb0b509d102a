#pragma once
// Reader for a KITTI raw drive directory (synced + rectified): velodyne_points/*.bin,
// image_00..03/*.png (whichever exist), oxts/*.txt, their timestamps, and the calibration
// files in the parent (date) folder. Yields SensorBatch objects in time order with random
// access by index or time.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/sensors/batch_source.hpp"

namespace terrascope {

struct KittiReaderOptions {
  bool load_images = true;
};

class KittiRawReader final : public BatchSource {
 public:
  // Throws IoError / ParseError / CalibrationError when the drive cannot be used at all.
  explicit KittiRawReader(const std::filesystem::path& drive_dir, KittiReaderOptions options = {});

  std::string name() const override { return drive_dir_.filename().string(); }
  std::size_t size() const override { return frames_.size(); }
  std::int64_t stamp_ns(std::size_t i) const override { return frames_.at(i).stamp_ns; }
  // The last frame whose time is ≤ t (the first frame for t before it); nothing when empty.
  std::optional<std::size_t> index_at(std::int64_t t_ns) const;

  // Reads frame i: throws IoError when its .bin cannot be read; problems inside a file are
  // counted warnings (see diagnostics()).
  SensorBatch read(std::size_t i) override;

  const std::filesystem::path& drive_dir() const { return drive_dir_; }
  std::shared_ptr<const RigCalibration> rig() const override { return rig_; }
  const std::vector<NavSample>& nav() const { return nav_; }
  const Diagnostics& diagnostics() const override { return diagnostics_; }
  std::filesystem::path bin_path(std::size_t i) const;
  // SemanticKITTI-style labels of frame i (uint32 per point, class in the low 16 bits) from
  // the .label file next to its sweep, if there is one.
  std::optional<std::vector<std::uint32_t>> labels(std::size_t i) const;

  // One velodyne_points .bin file: float32 (x, y, z, reflectance) records. A trailing partial
  // record and non-finite points are dropped and counted in `diag`, naming file and offset.
  static std::vector<LidarPoint> read_velodyne_bin(const std::filesystem::path& path, Diagnostics& diag);

 private:
  struct Frame {
    int id;  // the number in the file names
    std::int64_t stamp_ns;
    std::int64_t start_ns;  // sweep start and end, when timestamps_start/_end exist
    std::int64_t end_ns;
  };
  struct Camera {
    int kitti_id;  // 0..3
    std::vector<std::pair<std::int64_t, int>> by_time;  // (time, image id), in time order
  };

  cv::Mat read_camera_image(const std::filesystem::path& path, const CameraCalibration& camera);
  void index_frames();
  void load_oxts();
  void find_cameras();
  std::vector<FiringSpan> firings_of(std::size_t i, std::size_t point_count);

  std::filesystem::path drive_dir_;
  KittiReaderOptions options_;
  std::vector<Frame> frames_;
  std::vector<Camera> cameras_;
  std::vector<NavSample> nav_;
  std::shared_ptr<const RigCalibration> rig_;
  Diagnostics diagnostics_;
};

// The records of a velodyne_points .bin already in memory; `name` names it in warnings.
std::vector<LidarPoint> parse_velodyne_bin(std::span<const std::byte> bytes, const std::string& name,
                                           Diagnostics& diag);

}  // namespace terrascope
