#pragma once
// Turns what the robot link receives into SensorBatches (docs/architecture.md §7), one per rotation
// of the LiDAR, like a log's: the Velodyne data packets are decoded into sweeps by the same
// VelodyneDecoder that reads captures (repeated and out-of-order packets are refused there,
// losses estimated from packet-time gaps); a complete sweep waits — at most `wait_ns` of
// receive time — for the navigation that covers it and for the camera frames due in it, then
// goes out with them (a frame that comes after its sweep has gone goes with the next). No threads: the robot link feeds it, the tests feed it by hand.
//
// Navigation comes from the navigation datagrams. When none has come for `nav_silence_ns` (from
// the start of the link, or since the last one), the position packets' $GPRMC fixes stand in
// (latitude, longitude, course, as in a capture; altitude and tilt as the stream last had them).

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/link/link_health.hpp"
#include "core/sensors/rmc_navigation.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/sensors/velodyne_decoder.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {

struct AssemblerConfig {
  VelodyneDecoderConfig decoder{.max_reorder_ns = 1'000'000'000};
  // LiDAR packets are put back in time order within this many (a reordering link), ~4 ms.
  std::size_t reorder_depth = 8;
  std::int64_t wait_ns = 300'000'000;        // longest a complete sweep waits for navigation and images
  std::int64_t nav_margin_ns = 10'000'000;   // navigation wanted beyond each end of the sweep (as the simulator's logs)
  std::int64_t keep_nav_ns = 5'000'000'000;  // navigation history kept
  std::int64_t nav_silence_ns = 2'000'000'000;
  double min_course_speed_mps = 0.5;  // below it a $GPRMC course is not a heading
  // Decoded images waiting for their sweep: at most this many and this many bytes (one image of
  // the largest camera a profile may have, 8192 × 8192 × 3); beyond, the oldest go (counted).
  std::size_t max_images_waiting = 64;
  std::size_t max_image_bytes = 192U << 20;
};

class LiveBatchAssembler {
 public:
  explicit LiveBatchAssembler(AssemblerConfig config = {});

  // Sweeps completed before there is a rig wait up to 3 s for one (the profile comes on the
  // stream), then are counted and dropped (nothing to register them by).
  void set_rig(std::shared_ptr<const RigCalibration> rig) { rig_ = std::move(rig); }
  bool has_rig() const { return rig_ != nullptr; }

  void on_lidar(std::span<const std::byte> datagram, std::int64_t receive_ns);
  void on_position(std::span<const std::byte> datagram, std::int64_t receive_ns);
  void on_nav(std::span<const std::byte> datagram, std::int64_t receive_ns);
  void on_camera(CameraImage image, std::uint32_t sequence, std::size_t bytes, std::int64_t receive_ns);
  void on_malformed_frame(std::int64_t receive_ns);  // a camera frame that did not decode

  // The batches complete at `now_ns`, in time order (batch.index is left for the source).
  std::vector<SensorBatch> poll(std::int64_t now_ns);

  // The streams' part of the link health, rates as of `now_ns`.
  LinkHealth health(std::int64_t now_ns) const;
  const Diagnostics& diagnostics() const { return diagnostics_; }

 private:
  struct PendingSweep {
    LidarSweep sweep;
    std::size_t packets = 0;
    std::int64_t completed_ns = 0;  // receive time
  };
  struct CameraTrack {
    std::int64_t last_stamp_ns = 0;
    std::int64_t period_ns = 0;  // between its last two frames; 0 until known
    std::int64_t last_receive_ns = 0;
    std::uint32_t last_sequence = 0;
    bool seen = false;
  };
  struct HeldPacket {
    std::int64_t packet_ns;
    std::int64_t receive_ns;
    std::array<std::byte, velodyne::kDataPacketBytes> bytes;
  };
  void decode_lidar(std::span<const std::byte> datagram, std::int64_t receive_ns);
  bool ready(const PendingSweep& p, std::int64_t now_ns) const;
  SensorBatch make_batch(PendingSweep p);
  void add_nav(const NavSample& n);
  bool rmc_stands_in(std::int64_t now_ns) const;

  AssemblerConfig config_;
  std::shared_ptr<const RigCalibration> rig_;
  VelodyneDecoder decoder_;
  std::size_t packets_in_sweep_ = 0;
  std::vector<HeldPacket> held_;  // in time order, at most reorder_depth
  std::deque<PendingSweep> pending_;
  std::deque<NavSample> nav_;
  std::deque<CameraImage> images_;
  std::size_t image_bytes_ = 0;  // decoded, in images_
  std::map<int, CameraTrack> cameras_;
  std::optional<std::uint64_t> last_nav_sequence_;
  std::int64_t last_nav_datagram_ns_ = 0;  // receive time, 0: never
  std::int64_t first_heard_ns_ = 0;        // the first datagram of any stream, 0: none yet
  NavSample last_nav_;                     // of the navigation stream
  RmcNavigation rmc_;
  std::int64_t last_batch_end_ns_ = 0;  // images older than this missed their batch
  Diagnostics diagnostics_;
  LinkHealth health_;
  RateMeter lidar_rate_, position_rate_, nav_rate_, camera_rate_;
};

}  // namespace terrascope
