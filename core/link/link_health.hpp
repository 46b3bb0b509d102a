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

// What the link refused for not being what the robot sent (docs/link-security.md), and whether
// what it takes is authenticated at all.
struct LinkTrust {
  bool authenticated = false;           // the stream's handshake proved the link key on the connection now
  bool unauthenticated_sensor = false;  // the LiDAR is a bare sensor: its packets cannot be signed
  std::string robot;                    // the robot's name, as its handshake proved it
  std::uint64_t robot_epoch = 0;        // its session now (0: none yet)
  std::size_t forged = 0;               // UDP datagrams whose tag did not verify (or too short to carry one)
  std::size_t replayed = 0;             // authentic datagrams taken before, or of another session of the robot
  std::size_t too_far_ahead = 0;        // authentic, with a counter the robot cannot have reached
  std::size_t before_session = 0;       // authentic, before the stream's handshake named the robot's session
  std::size_t foreign_sender = 0;       // datagrams from an address that is not the robot's (or the sensor's)
  std::size_t stale = 0;                // authentic, stamped outside the window around their receive time
  std::size_t handshakes_failed = 0;    // stream connections whose robot did not prove the key
  std::size_t frames_forged = 0;        // stream frames whose tag did not verify (the connection dropped)
  std::size_t images_dropped = 0;       // decoded images over the memory budget
  std::size_t thread_faults = 0;        // errors caught at a receiving thread's root (it went on)
  std::size_t refused() const {
    return forged + replayed + too_far_ahead + before_session + foreign_sender + stale + frames_forged;
  }
};

struct LinkHealth {
  StreamHealth lidar, position, nav, camera;
  LinkTrust trust;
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
  std::size_t images_over_budget = 0;  // waited for their sweep beyond the assembler's budget: the oldest dropped
};

}  // namespace terrascope
