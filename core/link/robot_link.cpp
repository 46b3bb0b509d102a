#include "core/link/robot_link.hpp"

#include "core/link/camera_jpeg.hpp"

#include "core/link/robot_stream.hpp"
#include "core/link/tcp_socket.hpp"

namespace terrascope {
namespace {

std::int64_t system_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

RobotLink::RobotLink(RobotLinkConfig config)
    : config_(std::move(config)),
      assembler_(config_.assembler),
      batches_(config_.max_batches_waiting, OverflowPolicy::kDropOldest) {
  if (!config_.clock) config_.clock = system_now_ns;
  if (config_.profile) set_profile(*config_.profile);
  const std::pair<std::uint16_t, Kind> streams[] = {
      {config_.ports.lidar, Kind::kLidar}, {config_.ports.position, Kind::kPosition}, {config_.ports.nav, Kind::kNav}};
  for (const auto& [port, kind] : streams) {
    sockets_.push_back(std::make_unique<UdpSocket>(Endpoint{config_.listen_host, port}, config_.receive_buffer_bytes));
  }
  for (std::size_t i = 0; i < sockets_.size(); ++i) {
    threads_.emplace_back([this, i, s = streams[i]] { receive_udp(*sockets_[i], s.first, s.second); });
  }
  threads_.emplace_back([this] { receive_stream(); });
  threads_.emplace_back([this] { assemble(); });
}

RobotLink::~RobotLink() { stop(); }

void RobotLink::stop() {
  if (stop_.exchange(true)) return;
  wake_.notify_all();
  batches_.close();
  for (std::thread& t : threads_) t.join();
}

void RobotLink::set_profile(RobotProfile profile) {
  rig_ = std::make_shared<const RigCalibration>(profile.rig());
  profile_ = std::move(profile);
  const std::lock_guard lock(assembler_mutex_);
  assembler_.set_rig(rig_);
}

void RobotLink::receive_udp(UdpSocket& socket, std::uint16_t port, Kind kind) {
  Datagram d;
  d.kind = kind;
  while (!stop_.load()) {
    std::optional<std::size_t> n;
    try {
      n = socket.receive(d.bytes, std::chrono::milliseconds(100));
    } catch (const IoError& e) {
      const std::lock_guard lock(mutex_);
      last_error_ = e.what();
      continue;
    }
    if (!n) continue;
    d.receive_ns = now();
    d.size = static_cast<std::uint16_t>(*n);
    if (const auto recorder = this->recorder()) recorder->datagram(port, d.receive_ns, std::span(d.bytes).first(*n));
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
      stream_dropped(e);
      continue;
    }
    {
      const std::lock_guard lock(mutex_);
      stream_connected_ = true;
      ++stream_connects_;
    }
    try {
      read_stream(*connection, robot, buffer);
    } catch (const Error& e) {  // IoError, ParseError, ConfigError: drop the connection, make it again
      stream_dropped(e);
      continue;
    }
    const std::lock_guard lock(mutex_);
    stream_connected_ = false;
  }
}

void RobotLink::stream_dropped(const Error& e) {
  {
    const std::lock_guard lock(mutex_);
    last_error_ = std::string("robot stream: ") + e.what();
    stream_connected_ = false;
  }
  std::unique_lock lock(mutex_);
  wake_.wait_for(lock, config_.reconnect_period, [&] { return stop_.load(); });
}

void RobotLink::read_stream(TcpConnection& connection, const Endpoint& robot, std::span<std::byte> buffer) {
  RobotStreamReader reader;
  while (!stop_.load()) {
    const std::optional<std::size_t> n = connection.read(buffer, std::chrono::milliseconds(100));
    if (!n) throw IoError(robot.text() + ": the robot closed the stream");
    if (*n == 0) continue;
    const std::int64_t t = now();
    reader.feed(buffer.first(*n));
    while (std::optional<StreamFrame> frame = reader.next()) {
      if (const auto recorder = this->recorder()) recorder->frame(*frame);
      if (frame->type == StreamFrameType::kProfile) {
        take_profile(*frame, robot);
      } else if (frame->type == StreamFrameType::kStatus) {
        take_status(*frame, t, robot);
      } else {
        take_camera(*frame, t, robot);
      }
    }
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
  const std::lock_guard lock(mutex_);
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
  {
    const std::lock_guard lock(mutex_);
    stream_diagnostics_.merge(diag);
    cameras_.push_back(std::move(c));
    while (cameras_.size() > 64) cameras_.pop_front();  // the assembler is far behind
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
  return h;
}

std::optional<RobotProfile> RobotLink::profile() const {
  const std::lock_guard lock(mutex_);
  return profile_;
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
