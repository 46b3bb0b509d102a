#pragma once
// The operator station's end of the robot link (docs/architecture.md §7, docs/robot-link.md):
// receives the Velodyne data and position packets and the navigation datagrams on their UDP
// ports, keeps a TCP connection to the robot's stream (its profile, then camera frames) and
// makes it again whenever it drops, and assembles batches for the pipeline. The receiving
// threads only copy datagrams into a bounded queue and never wait for the pipeline: when the
// assembler lags, the oldest datagrams go (counted); when the pipeline lags, the oldest batches
// go (counted).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "core/base/bounded_queue.hpp"
#include "core/link/link_recording.hpp"
#include "core/link/live_batch_assembler.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/robot_stream.hpp"
#include "core/link/udp_socket.hpp"

namespace terrascope {

class TcpConnection;

struct RobotLinkConfig {
  std::string robot_host = "127.0.0.1";  // where the stream is (and where commands go)
  std::string listen_host = "0.0.0.0";   // where the UDP streams are received
  LinkPorts ports;
  // The robot's profile, when the operator has it; otherwise it comes first on the stream.
  std::optional<RobotProfile> profile;
  AssemblerConfig assembler;
  std::size_t max_batches_waiting = 8;
  std::size_t max_datagrams_waiting = 32768;  // ~1.8 s of HDL-32E packets
  std::chrono::milliseconds reconnect_period{500};
  std::size_t receive_buffer_bytes = 8U << 20;
  std::function<std::int64_t()> clock;  // receive time, ns; the system's real-time clock by default
};

class RobotLink {
 public:
  // Binds the UDP ports (IoError naming the port when one is taken) and starts receiving.
  explicit RobotLink(RobotLinkConfig config);
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  // The next assembled batch, waiting at most `timeout`; nothing on timeout or after stop().
  std::optional<SensorBatch> next_batch(std::chrono::milliseconds timeout);
  void stop();

  // Records everything received from now on into `recorder` (nothing: stop recording). The
  // robot's profile frame is written first, so a recording started mid-session is complete.
  void record_to(std::shared_ptr<LinkRecorder> recorder);
  bool recording() const { return recorder() != nullptr; }

  LinkHealth health() const;
  std::optional<RobotProfile> profile() const;  // given, or received on the stream
  // The robot's latest status report (its command gate's counts, speed), with its receive time.
  std::optional<std::pair<RobotStatus, std::int64_t>> robot_status() const;
  std::shared_ptr<const RigCalibration> rig() const;
  // The assembler's warnings and the stream's: status and camera frames that did not decode.
  Diagnostics diagnostics() const;
  const RobotLinkConfig& config() const { return config_; }

 private:
  enum class Kind : std::uint8_t { kLidar, kPosition, kNav };
  struct Datagram {
    Kind kind = Kind::kLidar;
    std::int64_t receive_ns = 0;
    std::uint16_t size = 0;
    std::array<std::byte, 1280> bytes{};  // larger than any of ours: cut, and refused by size
  };
  struct Camera {
    CameraImage image;
    std::uint32_t sequence = 0;
    std::size_t bytes = 0;
    std::int64_t receive_ns = 0;
    bool malformed = false;
  };
  void receive_udp(UdpSocket& socket, std::uint16_t port, Kind kind);
  void receive_stream();
  // The steps of receive_stream(): why the stream dropped noted, a reconnect period waited
  // (or until stop()); one connection's frames read until stop() (IoError when the robot
  // closes it); each kind of frame taken.
  void stream_dropped(const Error& e);
  void read_stream(TcpConnection& connection, const Endpoint& robot, std::span<std::byte> buffer);
  void take_profile(const StreamFrame& frame, const Endpoint& robot);
  void take_status(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot);
  void take_camera(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot);
  void assemble();
  void set_profile(RobotProfile profile);
  std::int64_t now() const { return config_.clock(); }

  RobotLinkConfig config_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;  // guards assembler_, profile_, rig_, stream health, cameras_
  std::condition_variable wake_;
  std::deque<Datagram> datagrams_;
  std::deque<Camera> cameras_;
  std::size_t datagrams_dropped_ = 0;
  LiveBatchAssembler assembler_;
  std::optional<RobotProfile> profile_;
  std::shared_ptr<const RigCalibration> rig_;
  bool stream_connected_ = false;
  std::size_t stream_connects_ = 0;
  std::string last_error_;
  BoundedQueue<SensorBatch> batches_;
  std::size_t batches_out_ = 0;
  mutable std::mutex assembler_mutex_;  // the assembler thread works under it; health() reads under it
  std::vector<std::unique_ptr<UdpSocket>> sockets_;
  // Not std::atomic<std::shared_ptr>: GCC 12's locks it with a pointer bit ThreadSanitizer cannot
  // see, so every recording would be reported as a race.
  std::shared_ptr<LinkRecorder> recorder() const;
  mutable std::mutex recorder_mutex_;  // guards recorder_
  std::shared_ptr<LinkRecorder> recorder_;
  std::optional<StreamFrame> profile_frame_;  // the last one received (under mutex_)
  std::optional<std::pair<RobotStatus, std::int64_t>> status_;
  Diagnostics stream_diagnostics_;  // frames that did not decode (under mutex_)
  std::vector<std::thread> threads_;
};

}  // namespace terrascope
