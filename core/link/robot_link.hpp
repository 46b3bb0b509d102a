#pragma once
// The operator station's end of the robot link (docs/architecture.md §7, docs/robot-link.md,
// docs/link-security.md): receives the Velodyne data and position packets and the navigation
// datagrams on their UDP ports, keeps an authenticated TCP connection to the robot's stream (its
// profile, then camera frames and status) and makes it again whenever it drops, and assembles
// batches for the pipeline.
//
// Nothing is taken that the robot did not send: UDP datagrams only from the robot's address (a
// bare sensor's from the sensor's), each opened by its stream's DatagramGate (the robot's tag,
// its current session, a counter not taken before) unless it comes from a bare sensor; the
// stream only after the robot proved the link key on the connection, every frame with its tag;
// stamps only within a window around their receive time. Everything refused is counted
// (LinkHealth::trust).
//
// Bounded: the receiving threads only copy datagrams into a queue of at most
// max_datagrams_waiting and never wait for the pipeline or the disk; decoded images wait within
// max_image_bytes; when the assembler lags, the oldest go (counted); when the pipeline lags, the
// oldest batches go (counted). An error at a thread's root is reported and counted, and the
// thread goes on.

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
#include "core/link/command_sender.hpp"
#include "core/link/datagram_seal.hpp"
#include "core/link/link_recording.hpp"
#include "core/link/live_batch_assembler.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/robot_stream.hpp"
#include "core/link/udp_socket.hpp"

namespace terrascope {

class TcpConnection;

struct RobotLinkConfig {
  std::string robot_host = "127.0.0.1";  // where the stream is (and where commands go)
  // Where the UDP streams are received; empty: the local address that faces the robot.
  std::string listen_host;
  LinkPorts ports;
  // The robot's profile, when the operator has it; otherwise it comes first on the stream.
  std::optional<RobotProfile> profile;
  // The link key. Empty: no robot to authenticate — only a bare sensor, which the profile must name.
  std::vector<std::uint8_t> link_key;
  std::uint64_t operator_epoch = 0;  // this station's session (link_epoch.hpp); 0: from the clock
  AssemblerConfig assembler;
  std::size_t max_batches_waiting = 8;
  std::size_t max_datagrams_waiting = 32768;  // ~1.8 s of HDL-32E packets
  std::size_t max_image_bytes = 192U << 20;   // decoded images waiting for the assembler (one 8192 × 8192 × 3)
  // Stamps (navigation, camera frames) are taken from this far before their receive time to
  // this far after it: a robot's clock must be synchronised with the station's.
  std::int64_t max_data_age_ns = 3'000'000'000;
  std::int64_t max_data_lead_ns = 1'000'000'000;
  std::chrono::milliseconds reconnect_period{500};
  std::chrono::milliseconds handshake_timeout{2000};
  std::size_t receive_buffer_bytes = 8U << 20;
  std::function<std::int64_t()> clock;  // receive time, ns; the system's real-time clock by default
};

class RobotLink {
 public:
  // Binds the UDP ports (IoError naming the port when one is taken) and starts receiving.
  // ConfigError without a key and without a bare sensor's address in the profile.
  explicit RobotLink(RobotLinkConfig config);
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  // The next assembled batch, waiting at most `timeout`; nothing on timeout or after stop().
  std::optional<SensorBatch> next_batch(std::chrono::milliseconds timeout);
  void stop();

  // Records everything taken from now on into `recorder` (nothing: stop recording), as the
  // robot sent it before it was sealed. The robot's profile frame is written first, so a
  // recording started mid-session is complete.
  void record_to(std::shared_ptr<LinkRecorder> recorder);
  bool recording() const { return recorder() != nullptr; }

  LinkHealth health() const;
  std::optional<RobotProfile> profile() const;  // given, or received on the stream
  // The robot and its session, once its stream's handshake proved them (commands are for it).
  std::optional<RobotSession> robot_session() const;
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
    std::array<std::byte, 1400> bytes{};  // larger than any of ours, sealed: cut, and refused by size
  };
  struct Camera {
    CameraImage image;
    std::uint32_t sequence = 0;
    std::size_t bytes = 0;
    std::int64_t receive_ns = 0;
    bool malformed = false;
  };
  // One UDP stream: its socket, its gate (nothing for a bare sensor's), whom it takes from.
  struct UdpStream {
    Kind kind;
    std::uint16_t port;
    SealedStream sealed;
    bool bare = false;  // a bare sensor's: unsigned
    UdpSender sender;
    std::unique_ptr<UdpSocket> socket;
    std::optional<DatagramGate> gate;  // made (again) when a handshake names the robot's session
    std::uint64_t session = 0;         // the session_ the gate is for
  };
  // A thread's loop, with a handler at its root: an error is reported and counted, and the
  // loop starts again (after a pause) until stop().
  void guarded(const char* what, const std::function<void()>& loop);
  void receive_udp(UdpStream& stream);
  bool take_datagram(UdpStream& stream, Datagram& d, const UdpSender& from);
  void receive_stream();
  void stream_dropped(const std::string& why);
  void read_stream(TcpConnection& connection, const Endpoint& robot, std::span<std::byte> buffer);
  void take_frame(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot);
  void take_profile(const StreamFrame& frame, const Endpoint& robot);
  void take_status(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot);
  void take_camera(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot);
  bool stamp_in_window(std::int64_t stamp_ns, std::int64_t receive_ns) const;
  void assemble();
  void set_profile(RobotProfile profile);
  std::int64_t now() const { return config_.clock(); }
  std::shared_ptr<LinkRecorder> recorder() const;

  RobotLinkConfig config_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> robot_epoch_{0};  // 0: not known yet
  std::atomic<std::uint64_t> session_{0};      // +1 per handshake: the UDP gates take its name and epoch
  std::optional<LinkMac> robot_mac_;           // robot → operator, for the robot the handshake proved (mutex_)
  mutable std::mutex mutex_;  // guards what follows, to `status_`
  std::condition_variable wake_;
  std::deque<Datagram> datagrams_;
  std::deque<Camera> cameras_;
  std::size_t camera_bytes_ = 0;  // decoded, in cameras_
  std::size_t datagrams_dropped_ = 0;
  LinkTrust trust_;
  std::optional<RobotProfile> profile_;
  std::shared_ptr<const RigCalibration> rig_;
  bool stream_connected_ = false;
  bool robot_heard_ = false;  // datagrams came before a handshake: reconnect at once
  std::size_t stream_connects_ = 0;
  std::string last_error_;
  std::size_t batches_out_ = 0;
  std::optional<StreamFrame> profile_frame_;  // the last one received
  std::optional<std::pair<RobotStatus, std::int64_t>> status_;
  Diagnostics stream_diagnostics_;  // frames that did not decode
  LiveBatchAssembler assembler_;
  mutable std::mutex assembler_mutex_;  // the assembler thread works under it; health() reads under it
  BoundedQueue<SensorBatch> batches_;
  // Not std::atomic<std::shared_ptr>: GCC 12's locks it with a pointer bit ThreadSanitizer cannot
  // see, so every recording would be reported as a race.
  mutable std::mutex recorder_mutex_;  // guards recorder_
  std::shared_ptr<LinkRecorder> recorder_;
  std::vector<std::unique_ptr<UdpStream>> streams_;
  std::vector<std::thread> threads_;
};

}  // namespace terrascope
