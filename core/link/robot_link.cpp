#include "core/base/timestamp.hpp"
#include "core/link/robot_link.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "core/base/wire_bytes.hpp"
#include "core/link/camera_jpeg.hpp"
#include "core/link/link_epoch.hpp"
#include "core/link/robot_stream.hpp"
#include "core/link/stream_session.hpp"
#include "core/link/tcp_socket.hpp"

namespace terrascope {
namespace {

constexpr std::size_t kMaxImagesWaiting = 64;

}  // namespace

RobotLink::RobotLink(RobotLinkConfig config)
    : config_(std::move(config)),
      assembler_(config_.assembler),
      batches_(config_.max_batches_waiting, OverflowPolicy::kDropOldest) {
  if (!config_.clock) config_.clock = wall_clock_ns;
  if (config_.operator_epoch == 0) config_.operator_epoch = link_epoch_from_clock(config_.clock);
  const bool bare_sensor = config_.profile && !config_.profile->sensor_host.empty();
  if (config_.link_key.empty() && !bare_sensor) {
    throw ConfigError("robot link: no link key, and no bare sensor's address in the profile ([lidar] sensor_address): "
                      "nothing could be authenticated");
  }
  if (config_.profile) set_profile(*config_.profile);
  if (config_.listen_host.empty()) config_.listen_host = local_address_towards(config_.robot_host);
  trust_.unauthenticated_sensor = bare_sensor;
  const UdpSender robot = sender_of(Endpoint{config_.robot_host, 0});
  const UdpSender sensor = bare_sensor ? sender_of(Endpoint{config_.profile->sensor_host, 0}) : robot;
  const bool keyed = !config_.link_key.empty();
  const auto add = [&](Kind kind, std::uint16_t port, SealedStream sealed, bool bare) {
    auto s = std::make_unique<UdpStream>(UdpStream{kind, port, sealed, bare, bare ? sensor : robot, nullptr, std::nullopt, 0});
    s->socket = std::make_unique<UdpSocket>(Endpoint{config_.listen_host, port}, config_.receive_buffer_bytes);
    streams_.push_back(std::move(s));
  };
  add(Kind::kLidar, config_.ports.lidar, SealedStream::kLidar, bare_sensor);
  add(Kind::kPosition, config_.ports.position, SealedStream::kPosition, bare_sensor);
  if (keyed) add(Kind::kNav, config_.ports.nav, SealedStream::kNav, false);
  for (auto& s : streams_) {
    threads_.emplace_back([this, stream = s.get()] { guarded("UDP receive", [&] { receive_udp(*stream); }); });
  }
  if (keyed) threads_.emplace_back([this] { guarded("robot stream", [&] { receive_stream(); }); });
  threads_.emplace_back([this] { guarded("batch assembly", [&] { assemble(); }); });
}

RobotLink::~RobotLink() { stop(); }

void RobotLink::stop() {
  if (stop_.exchange(true)) return;
  wake_.notify_all();
  batches_.close();
  for (std::thread& t : threads_) t.join();
}

void RobotLink::guarded(const char* what, const std::function<void()>& loop) {
  while (!stop_.load()) {
    std::string why;
    try {
      loop();
      return;
    } catch (const std::exception& e) {
      why = e.what();
    } catch (...) {
      why = "an exception of unknown type";
    }
    {
      const std::lock_guard lock(mutex_);
      ++trust_.thread_faults;
      last_error_ = std::string(what) + ": " + why + " (caught; it goes on)";
    }
    std::fprintf(stderr, "terrascope: robot link, %s: %s (caught; it goes on)\n", what, why.c_str());
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, std::chrono::milliseconds(100), [&] { return stop_.load(); });
  }
}

void RobotLink::set_profile(RobotProfile profile) {
  rig_ = std::make_shared<const RigCalibration>(profile.rig());
  profile_ = std::move(profile);
  const std::lock_guard lock(assembler_mutex_);
  assembler_.set_rig(rig_);
}

bool RobotLink::stamp_in_window(std::int64_t stamp_ns, std::int64_t receive_ns) const {
  if (!wire::stamp_in_range(stamp_ns)) return false;
  return stamp_ns >= receive_ns - config_.max_data_age_ns && stamp_ns <= receive_ns + config_.max_data_lead_ns;
}

// Whether a datagram is taken: from the right address, sealed by the robot for its session and
// never taken before (a bare sensor's as it is), stamped within the window. Its message moves to
// the front of d.bytes.
bool RobotLink::take_datagram(UdpStream& stream, Datagram& d, const UdpSender& from) {
  if (!from.same_host(stream.sender)) {
    const std::lock_guard lock(mutex_);
    ++trust_.foreign_sender;
    return false;
  }
  if (!stream.bare) {
    if (const std::uint64_t session = session_.load(); session != stream.session) {
      const std::lock_guard lock(mutex_);  // a handshake since: the robot's name and epoch
      if (!stream.gate || stream.gate->robot() != robot_mac_->robot()) stream.gate.emplace(*robot_mac_, stream.sealed);
      stream.gate->set_epoch(robot_epoch_.load());
      stream.session = session_.load();
    }
    if (!stream.gate) {  // no handshake yet: neither the robot's name nor its session is known
      {
        const std::lock_guard lock(mutex_);
        ++trust_.before_session;
        robot_heard_ = true;  // the robot is up: the stream tries again now, not after its period
      }
      wake_.notify_all();
      return false;
    }
    DatagramVerdict verdict = DatagramVerdict::kAccepted;
    const auto message = stream.gate->open(std::span(d.bytes).first(d.size), verdict);
    if (!message) {
      const std::lock_guard lock(mutex_);
      switch (verdict) {
        case DatagramVerdict::kMalformed:
        case DatagramVerdict::kForged: ++trust_.forged; break;
        case DatagramVerdict::kOtherSession:
        case DatagramVerdict::kReplayed: ++trust_.replayed; break;
        case DatagramVerdict::kTooFarAhead: ++trust_.too_far_ahead; break;
        case DatagramVerdict::kNoSession: ++trust_.before_session; break;
        case DatagramVerdict::kAccepted: break;
      }
      return false;
    }
    d.size = static_cast<std::uint16_t>(message->size());  // it starts at d.bytes already
  }
  if (stream.kind == Kind::kNav && d.size >= 24) {
    std::int64_t stamp = 0;
    std::memcpy(&stamp, d.bytes.data() + 16, sizeof stamp);
    if (!stamp_in_window(stamp, d.receive_ns)) {
      const std::lock_guard lock(mutex_);
      ++trust_.stale;
      return false;
    }
  }
  return true;
}

void RobotLink::receive_udp(UdpStream& stream) {
  Datagram d;
  d.kind = stream.kind;
  UdpSender from;
  while (!stop_.load()) {
    std::optional<std::size_t> n;
    try {
      n = stream.socket->receive(d.bytes, std::chrono::milliseconds(100), &from);
    } catch (const IoError& e) {
      const std::lock_guard lock(mutex_);
      last_error_ = e.what();
      continue;
    }
    if (!n) continue;
    d.receive_ns = now();
    d.size = static_cast<std::uint16_t>(*n);
    if (!take_datagram(stream, d, from)) continue;
    if (const auto recorder = this->recorder()) recorder->datagram(stream.port, d.receive_ns, std::span(d.bytes).first(d.size));
    {
      const std::lock_guard lock(mutex_);
      if (datagrams_.size() >= config_.max_datagrams_waiting) {
        datagrams_.pop_front();
        ++datagrams_dropped_;
      }
      datagrams_.push_back(d);
    }
    wake_.notify_one();
  }
}

void RobotLink::receive_stream() {
  const Endpoint robot{config_.robot_host, config_.ports.stream};
  std::vector<std::byte> buffer(256 * 1024);
  while (!stop_.load()) {
    std::unique_ptr<TcpConnection> connection;
    try {
      connection = TcpConnection::connect(robot, std::chrono::milliseconds(1000));
    } catch (const IoError& e) {
      stream_dropped(std::string("robot stream: ") + e.what());
      continue;
    }
    try {
      read_stream(*connection, robot, buffer);
    } catch (const Error& e) {  // IoError, ParseError, AuthError, ConfigError: drop the connection, make it again
      stream_dropped(std::string("robot stream: ") + e.what());
      continue;
    }
    const std::lock_guard lock(mutex_);
    stream_connected_ = false;
    trust_.authenticated = false;
  }
}

void RobotLink::stream_dropped(const std::string& why) {
  std::unique_lock lock(mutex_);
  last_error_ = why;
  stream_connected_ = false;
  trust_.authenticated = false;
  robot_heard_ = false;
  // The robot's datagrams before a handshake hurry the next try, but never to more than 20 a second.
  const auto hurried = std::min<std::chrono::milliseconds>(config_.reconnect_period, std::chrono::milliseconds(50));
  wake_.wait_for(lock, hurried, [&] { return stop_.load(); });
  wake_.wait_for(lock, config_.reconnect_period - hurried, [&] { return stop_.load() || robot_heard_; });
}

void RobotLink::read_stream(TcpConnection& connection, const Endpoint& robot, std::span<std::byte> buffer) {
  RobotStreamReader reader(RobotStreamReader::Mode::kLink);
  std::string pinned;  // the robot's name: the profile's, or the first handshake's
  {
    const std::lock_guard lock(mutex_);
    if (profile_) pinned = profile_->name;
  }
  OperatorHandshake handshake(config_.link_key, pinned, config_.operator_epoch);
  std::optional<StreamSealer> frames;
  const auto handshake_failed = [&] {
    const std::lock_guard lock(mutex_);
    ++trust_.handshakes_failed;
  };
  connection.write_all(handshake.hello(), std::chrono::milliseconds(1000));
  const auto deadline = std::chrono::steady_clock::now() + config_.handshake_timeout;
  while (!stop_.load()) {
    const std::optional<std::size_t> n = connection.read(buffer, std::chrono::milliseconds(100));
    if (!n) {
      if (!frames) handshake_failed();
      throw IoError(robot.text() + ": the robot closed the stream");
    }
    if (!frames && std::chrono::steady_clock::now() > deadline) {
      handshake_failed();
      throw IoError(robot.text() + ": no welcome within the handshake's time: not our robot, or not answering");
    }
    if (*n == 0) continue;
    const std::int64_t t = now();
    reader.feed(buffer.first(*n));
    if (!frames && reader.buffered_bytes() > 4096) {
      handshake_failed();
      throw ParseError(robot.text() + ": more than a welcome before the handshake");
    }
    while (std::optional<StreamFrame> frame = reader.next()) {
      if (!frames) {
        std::vector<std::byte> auth;
        try {
          auth = handshake.on_welcome(*frame);
        } catch (const Error&) {
          handshake_failed();
          throw;
        }
        connection.write_all(auth, std::chrono::milliseconds(1000));
        frames = handshake.robot_frames();
        reader.expect_tags();
        const std::lock_guard lock(mutex_);
        robot_mac_ = handshake.keys().robot_to_operator;
        robot_epoch_.store(handshake.transcript().robot_epoch);
        session_.fetch_add(1);
        trust_.authenticated = true;
        trust_.robot = handshake.robot_name();
        trust_.robot_epoch = handshake.transcript().robot_epoch;
        stream_connected_ = true;
        ++stream_connects_;
        continue;
      }
      try {
        frames->open(*frame);
      } catch (const AuthError&) {
        const std::lock_guard lock(mutex_);
        ++trust_.frames_forged;
        throw;
      }
      take_frame(*frame, t, robot);
    }
  }
}

void RobotLink::take_frame(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot) {
  if (const auto recorder = this->recorder()) recorder->frame(frame);
  switch (frame.type) {
    case StreamFrameType::kProfile: take_profile(frame, robot); break;
    case StreamFrameType::kStatus: take_status(frame, receive_ns, robot); break;
    case StreamFrameType::kCameraJpeg: take_camera(frame, receive_ns, robot); break;
    default: throw ParseError(robot.text() + ": a handshake frame after the handshake");
  }
}

void RobotLink::take_profile(const StreamFrame& frame, const Endpoint& robot) {
  {
    const std::lock_guard lock(mutex_);
    profile_frame_ = frame;
  }
  if (config_.profile) return;  // the operator's own profile wins
  const std::string_view text(reinterpret_cast<const char*>(frame.payload.data()), frame.payload.size());
  RobotProfile p = parse_robot_profile(text, "the robot's profile (" + robot.text() + ")");
  p.key_file.clear();  // a robot's word on where the operator keeps its key is not taken
  p.sensor_host.clear();
  const std::lock_guard lock(mutex_);
  if (p.name != trust_.robot) {
    throw AuthError(robot.text() + ": the profile names robot \"" + p.name + "\", the handshake proved \"" +
                    trust_.robot + "\"");
  }
  set_profile(std::move(p));
}

void RobotLink::take_status(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot) {
  Diagnostics diag;
  const auto status = decode_robot_status(frame.payload, diag, robot.text());
  const std::lock_guard lock(mutex_);
  if (status) status_ = {*status, receive_ns};
  stream_diagnostics_.merge(diag);
}

void RobotLink::take_camera(const StreamFrame& frame, std::int64_t receive_ns, const Endpoint& robot) {
  Camera c;
  c.receive_ns = receive_ns;
  c.bytes = frame.payload.size();
  Diagnostics diag;
  std::optional<CameraFrame> f = decode_camera_frame(frame.payload, diag, robot.text());
  if (f && !stamp_in_window(f->stamp_ns, receive_ns)) {
    const std::lock_guard lock(mutex_);
    ++trust_.stale;
    return;
  }
  if (f) {
    c.image.camera_index = f->camera_index;
    c.image.stamp_ns = f->stamp_ns;
    c.sequence = f->sequence;
    std::shared_ptr<const RigCalibration> rig;
    {
      const std::lock_guard lock(mutex_);
      rig = rig_;
    }
    // Before the profile, or for a camera it does not have, there is no size to check against.
    if (rig && f->camera_index < static_cast<int>(rig->cameras.size())) {
      c.image.bgr = decode_camera_jpeg(f->jpeg, rig->cameras[static_cast<std::size_t>(f->camera_index)], diag,
                                       robot.text());
    }
  }
  c.malformed = !f || c.image.bgr.empty();
  const std::size_t decoded = c.image.bgr.total() * c.image.bgr.elemSize();
  {
    const std::lock_guard lock(mutex_);
    stream_diagnostics_.merge(diag);
    // The assembler is far behind: the oldest images go, within the count and the memory budget.
    while (!cameras_.empty() &&
           (cameras_.size() >= kMaxImagesWaiting || camera_bytes_ + decoded > config_.max_image_bytes)) {
      camera_bytes_ -= cameras_.front().image.bgr.total() * cameras_.front().image.bgr.elemSize();
      cameras_.pop_front();
      ++trust_.images_dropped;
    }
    if (decoded > config_.max_image_bytes) {
      ++trust_.images_dropped;
      return;
    }
    camera_bytes_ += decoded;
    cameras_.push_back(std::move(c));
  }
  wake_.notify_one();
}

void RobotLink::assemble() {
  std::deque<Datagram> datagrams;
  std::deque<Camera> cameras;
  while (!stop_.load()) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, std::chrono::milliseconds(20),
                     [&] { return stop_.load() || !datagrams_.empty() || !cameras_.empty(); });
      datagrams.swap(datagrams_);
      cameras.swap(cameras_);
      camera_bytes_ = 0;
    }
    std::vector<SensorBatch> ready;
    {
      const std::lock_guard lock(assembler_mutex_);
      for (const Datagram& d : datagrams) {
        const std::span<const std::byte> bytes = std::span(d.bytes).first(d.size);
        switch (d.kind) {
          case Kind::kLidar:
            assembler_.on_lidar(bytes, d.receive_ns);
            break;
          case Kind::kPosition:
            assembler_.on_position(bytes, d.receive_ns);
            break;
          case Kind::kNav:
            assembler_.on_nav(bytes, d.receive_ns);
            break;
        }
      }
      for (Camera& c : cameras) {
        if (c.malformed) {
          assembler_.on_malformed_frame(c.receive_ns);
        } else {
          assembler_.on_camera(std::move(c.image), c.sequence, c.bytes, c.receive_ns);
        }
      }
      ready = assembler_.poll(now());
    }
    datagrams.clear();
    cameras.clear();
    for (SensorBatch& b : ready) {
      batches_.push(std::move(b));
    }
  }
}

void RobotLink::record_to(std::shared_ptr<LinkRecorder> recorder) {
  if (recorder) {
    const std::lock_guard lock(mutex_);
    if (profile_frame_) recorder->frame(*profile_frame_);
  }
  const std::lock_guard lock(recorder_mutex_);
  recorder_ = std::move(recorder);
}

std::optional<SensorBatch> RobotLink::next_batch(std::chrono::milliseconds timeout) {
  std::optional<SensorBatch> b = batches_.pop_for(timeout);
  if (b) {
    const std::lock_guard lock(mutex_);
    ++batches_out_;
  }
  return b;
}

LinkHealth RobotLink::health() const {
  LinkHealth h;
  {
    const std::lock_guard lock(assembler_mutex_);
    h = assembler_.health(config_.clock());
  }
  const std::lock_guard lock(mutex_);
  h.stream_connected = stream_connected_;
  h.stream_connects = stream_connects_;
  h.last_error = last_error_;
  h.batches = batches_out_;
  h.batches_dropped = batches_.dropped();
  h.datagrams_dropped = datagrams_dropped_;
  h.trust = trust_;
  h.trust.images_dropped += h.images_over_budget;  // the assembler's budget too
  return h;
}

std::optional<RobotProfile> RobotLink::profile() const {
  const std::lock_guard lock(mutex_);
  return profile_;
}

std::optional<RobotSession> RobotLink::robot_session() const {
  const std::lock_guard lock(mutex_);
  if (trust_.robot_epoch == 0) return std::nullopt;
  return RobotSession{trust_.robot, trust_.robot_epoch};
}

std::optional<std::pair<RobotStatus, std::int64_t>> RobotLink::robot_status() const {
  const std::lock_guard lock(mutex_);
  return status_;
}

std::shared_ptr<LinkRecorder> RobotLink::recorder() const {
  const std::lock_guard lock(recorder_mutex_);
  return recorder_;
}

std::shared_ptr<const RigCalibration> RobotLink::rig() const {
  const std::lock_guard lock(mutex_);
  return rig_;
}

Diagnostics RobotLink::diagnostics() const {
  Diagnostics d;
  {
    const std::lock_guard lock(assembler_mutex_);
    d = assembler_.diagnostics();
  }
  const std::lock_guard lock(mutex_);
  d.merge(stream_diagnostics_);
  return d;
}

}  // namespace terrascope
