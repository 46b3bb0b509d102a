#pragma once
// Turns a stream of Velodyne data packets (HDL-32E or VLP-16) into LidarSweeps: one sweep per
// rotation, cut where the azimuth wraps, every firing sequence with its own time and its own
// FiringSpan so registration can take the pose at that time (docs/architecture.md §3, Time).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "core/base/error.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {

struct VelodyneDecoderConfig {
  // The model to assume when a packet's factory bytes are 0 (older firmware).
  VelodyneModel fallback_model = VelodyneModel::kHdl32e;
  // A packet arriving later than this many packet periods after the previous one means that
  // packets were lost (Velodyne packets carry no sequence number).
  double lost_gap_factor = 1.5;
  // A sweep is cut after this many firing sequences even without an azimuth wrap (a sensor
  // that has stopped spinning): about 1 s of either sensor.
  std::size_t max_sweep_firings = 20'000;
  // A packet stamped up to this much before the previous one is out of order and dropped;
  // earlier still, the sensor's time was reset (a new sweep begins). 0: every step back is a
  // reset (captures); the live link allows 1 s.
  std::int64_t max_reorder_ns = 0;
};

struct VelodyneDecoderStats {
  std::size_t packets = 0;            // data packets decoded
  std::size_t rejected_packets = 0;   // failed validation, or repeated / overlapping times
  std::size_t lost_packets = 0;       // estimated from gaps in the packet times
  std::size_t firing_sequences = 0;   // one per HDL-32E block, two per VLP-16 block (per return pair in dual mode)
  std::size_t laser_firings = 0;      // firing slots: sequences × lasers
  std::size_t returns = 0;            // points emitted (non-zero distances)
  std::size_t duplicate_returns = 0;  // dual mode: a strongest return identical to the last one, not emitted twice
  std::size_t sweeps = 0;             // sweeps emitted, by push() and flush()
};

class VelodyneDecoder {
 public:
  explicit VelodyneDecoder(VelodyneDecoderConfig config = {});

  // Decodes one data-packet payload captured (or received) at `capture_ns` and returns the
  // sweeps it completed: usually none, one where the azimuth wrapped. Bad packets are counted
  // warnings naming `where` ("packet N" when empty) and are skipped.
  std::vector<LidarSweep> push(std::span<const std::byte> payload, std::int64_t capture_ns,
                               std::string_view where = {});

  // The sweep in progress, if it has any firing; the decoder starts afresh.
  std::optional<LidarSweep> flush();

  const VelodyneDecoderStats& stats() const { return stats_; }
  const Diagnostics& diagnostics() const { return diagnostics_; }
  // The model of the last packet decoded.
  std::optional<VelodyneModel> model() const { return model_; }

 private:
  struct Firing;

  bool check_packet_time(std::int64_t packet_ns, std::int64_t period_ns, const std::string& where);
  void add_packet(const DecodedPacket& packet, VelodyneModel model, std::int64_t packet_ns);
  void add_firing(const Firing& firing, VelodyneModel model);
  void end_sweep();

  VelodyneDecoderConfig config_;
  VelodyneDecoderStats stats_;
  Diagnostics diagnostics_;
  std::optional<VelodyneModel> model_;
  std::optional<std::int64_t> last_packet_ns_;
  std::optional<std::int64_t> last_firing_ns_;
  std::optional<std::uint16_t> last_azimuth_cdeg_;
  LidarSweep sweep_;
  std::size_t sweep_firings_ = 0;
  std::vector<LidarSweep> done_;
};

// The absolute time of a packet stamped `timestamp_us` past some hour: the hour that puts it
// nearest to `capture_ns` (a receive or capture time that is good to well under 30 min).
// `capture_ns` must be within ±2^61 (the decoder rejects packets outside).
std::int64_t velodyne_packet_time_ns(std::uint32_t timestamp_us, std::int64_t capture_ns);

// A return at `range_m` along azimuth α (clockwise seen from above, 0 = forward) and
// elevation ω, in our LiDAR frame (x forward, y left, z up):
// x = r·cos ω·cos α, y = −r·cos ω·sin α, z = r·sin ω.
LidarPoint velodyne_point(double range_m, double azimuth_rad, double elevation_rad, float intensity);

}  // namespace terrascope
