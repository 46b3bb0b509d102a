#pragma once
// A Velodyne capture (pcap) as a log: one batch per rotation of the sensor (docs/architecture.md §7).
// The capture is indexed once at construction (where each sweep starts, which $GPRMC fixes the
// position packets carry); read(i) decodes sweep i again from the capture, so memory does not
// grow with its length. The position packets' fixes become navigation samples: latitude,
// longitude and course over ground (a heading, held while the sensor stands still, when the
// course means nothing); a fix has no altitude and no attitude. A capture without them plays
// as sensor-frame sweeps: its batches have no navigation and register nothing.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/sensors/batch_source.hpp"
#include "core/logs/pcap_reader.hpp"
#include "core/sensors/velodyne_decoder.hpp"

namespace terrascope {

struct PcapSourceOptions {
  VelodyneDecoderConfig decoder;
  double min_course_speed_mps = 0.5;  // slower, the course over ground is not a heading
  // Called while the capture is indexed with the fraction of its bytes read so far (last 1.0),
  // for a progress bar.
  std::function<void(double)> on_index_progress;
};

class VelodynePcapSource final : public BatchSource {
 public:
  // Throws IoError / ParseError when the file is not a capture we read, Error when it holds no
  // Velodyne sweep.
  explicit VelodynePcapSource(const std::filesystem::path& path, PcapSourceOptions options = {});

  std::string name() const override { return path_.filename().string(); }
  std::size_t size() const override { return sweeps_.size(); }
  std::int64_t stamp_ns(std::size_t i) const override { return sweeps_.at(i).stamp_ns; }
  SensorBatch read(std::size_t i) override;
  std::shared_ptr<const RigCalibration> rig() const override { return rig_; }
  const Diagnostics& diagnostics() const override { return diagnostics_; }

  bool has_navigation() const { return !nav_.empty(); }
  std::optional<VelodyneModel> model() const { return model_; }

 private:
  struct Sweep {
    std::int64_t stamp_ns = 0;       // its first firing
    std::size_t start_packet = 0;    // data packet to start decoding at (the one before it begins)
  };

  std::filesystem::path path_;
  PcapSourceOptions options_;
  std::vector<Sweep> sweeps_;
  std::vector<NavSample> nav_;
  std::optional<VelodyneModel> model_;
  std::shared_ptr<RigCalibration> rig_;
  Diagnostics diagnostics_;
  // Where sequential reads are: the open capture, its decoder, sweeps it decoded ahead.
  std::unique_ptr<PcapReader> reader_;
  std::unique_ptr<VelodyneDecoder> decoder_;
  std::size_t packet_ = 0, next_ = 0;
  std::size_t data_packets_ = 0;  // in the capture
  std::vector<LidarSweep> pending_;
  bool ended_ = false;
};

}  // namespace terrascope
