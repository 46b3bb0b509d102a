#pragma once
// The robot link's health, per stream (docs/architecture.md §7: always visible to the operator):
// what arrived, what was lost or refused, the rate over the last second, when the stream was
// last heard and how late its data came. Times are the receiver's clock (ns); the tests inject
// them.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace terrascope {

// Events per second over the last second: the ten whole 100 ms slots before the current one.
class RateMeter {
 public:
  void add(std::int64_t now_ns, std::size_t count = 1);
  double per_second(std::int64_t now_ns) const;

 private:
  static constexpr std::int64_t kBucketNs = 100'000'000;
  std::array<std::size_t, 11> counts_{};    // ten whole slots and the one in progress
  std::array<std::int64_t, 11> bucket_{};  // which 100 ms slot each count belongs to
};

struct StreamHealth {
  std::size_t received = 0;  // datagrams (UDP) or frames (the TCP stream)
  std::size_t bytes = 0;
  std::size_t lost = 0;      // estimated: Velodyne from packet-time gaps, navigation from sequence gaps
  std::size_t rejected = 0;  // malformed, repeated or out of order: not used
  double rate_hz = 0.0;      // received per second, over the last second
  std::int64_t last_seen_ns = 0;  // 0: never
  double latency_ms = std::numeric_limits<double>::quiet_NaN();  // receive time − data time, last one

  double loss_fraction() const {
    const double all = static_cast<double>(received + lost);
    return all > 0.0 ? static_cast<double>(lost) / all : 0.0;
  }
};

struct LinkHealth {
  StreamHealth lidar, position, nav, camera;
  bool stream_connected = false;   // the TCP stream (profile, cameras)
  std::size_t stream_connects = 0;  // connections made, the first included
  std::string last_error;           // the link's latest problem, for the status line
  bool profile_received = false;
  std::size_t batches = 0;                   // handed to the pipeline
  std::size_t batches_dropped = 0;           // waited too long for the pipeline: the oldest go first
  std::size_t sweeps_without_profile = 0;    // complete sweeps that waited 3 s for the robot's profile in vain
  std::size_t datagrams_dropped = 0;         // the receive queue overflowed (the assembler lagged)
  std::size_t images_late = 0;     // came after their batch had gone: they go with the next one
  std::size_t images_too_old = 0;  // came more than 2 s after their batch: dropped
};

}  // namespace terrascope
