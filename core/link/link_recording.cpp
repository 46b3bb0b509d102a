#include "core/link/link_recording.hpp"

#include <deque>
#include <limits>

#include "core/link/camera_jpeg.hpp"

#include "core/logs/pcap_reader.hpp"

namespace terrascope {
namespace {

constexpr const char* kProfile = "profile.toml";
constexpr const char* kPcap = "link.pcap";
constexpr const char* kStream = "stream.bin";

}  // namespace

bool is_link_recording(const std::filesystem::path& folder) {
  std::error_code ec;
  return std::filesystem::is_regular_file(folder / kProfile, ec) && std::filesystem::is_regular_file(folder / kPcap, ec);
}

LinkRecorder::LinkRecorder(const std::filesystem::path& folder, const std::optional<RobotProfile>& profile)
    : folder_(folder) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw IoError(folder.string() + ": cannot create the recording folder: " + ec.message());
  if (profile) {
    RobotProfile shared = *profile;
    shared.key_file.clear();  // a recording is shared; where this station keeps its key is not
    write_robot_profile(shared, folder / kProfile);
    profile_written_ = true;
  }
  pcap_.emplace(folder / kPcap);
  stream_.open(folder / kStream, std::ios::binary | std::ios::trunc);
  if (!stream_) throw IoError((folder / kStream).string() + ": cannot create");
  writer_ = std::thread([this] { write_loop(); });
}

LinkRecorder::~LinkRecorder() {
  try {
    close();
  } catch (const Error&) {
    // Reported by close() to those who call it; a destructor cannot.
  }
}

void LinkRecorder::enqueue(Item item) {
  {
    const std::lock_guard lock(mutex_);
    if (closing_ || !error_.empty()) return;
    if (queued_bytes_ + item.bytes.size() > kMaxQueuedBytes) {
      ++dropped_;
      return;
    }
    queued_bytes_ += item.bytes.size();
    queue_.push_back(std::move(item));
  }
  wake_.notify_one();
}

void LinkRecorder::datagram(std::uint16_t port, std::int64_t receive_ns, std::span<const std::byte> payload) {
  enqueue(Item{false, port, receive_ns, StreamFrameType::kProfile, std::vector<std::byte>(payload.begin(), payload.end())});
}

void LinkRecorder::frame(const StreamFrame& f) { enqueue(Item{true, 0, 0, f.type, f.payload}); }

void LinkRecorder::write_loop() {
  for (;;) {
    Item item;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;  // closing, everything written
      item = std::move(queue_.front());
      queue_.pop_front();
      queued_bytes_ -= item.bytes.size();
      if (!error_.empty()) continue;  // a full disk: the rest is not written
    }
    write(item);
  }
}

void LinkRecorder::write(const Item& item) {
  std::string error;
  if (!item.is_frame) {
    try {
      pcap_->write_udp(item.receive_ns, item.port, item.port, item.bytes);
    } catch (const Error& e) {
      error = e.what();  // a full disk: stop recording, keep what is there
    }
  } else {
    if (item.type == StreamFrameType::kProfile && !profile_written_) {
      std::ofstream out(folder_ / kProfile, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(item.bytes.data()), static_cast<std::streamsize>(item.bytes.size()));
      if (!out) error = (folder_ / kProfile).string() + ": cannot write";
      profile_written_ = true;
    }
    const std::vector<std::byte> bytes = encode_stream_frame(item.type, item.bytes);
    stream_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!stream_ && error.empty()) error = (folder_ / kStream).string() + ": cannot write (disk full?)";
  }
  const std::lock_guard lock(mutex_);
  if (!error.empty()) {
    if (error_.empty()) error_ = error;
    return;
  }
  ++(item.is_frame ? frames_ : datagrams_);
}

void LinkRecorder::close() {
  {
    const std::lock_guard lock(mutex_);
    closing_ = true;
  }
  wake_.notify_all();
  if (writer_.joinable()) writer_.join();
  std::string error;
  if (pcap_) {
    try {
      pcap_->close();
    } catch (const Error& e) {
      error = e.what();
    }
    pcap_.reset();
  }
  if (stream_.is_open()) {
    stream_.close();
    if (!stream_ && error.empty()) error = (folder_ / kStream).string() + ": cannot write (disk full?)";
  }
  const std::lock_guard lock(mutex_);
  if (error_.empty()) error_ = error;
  if (error_.empty() && dropped_ > 0) {
    error_ = std::to_string(dropped_) + " datagrams and frames not recorded: the disk fell behind the link";
  }
  if (!error_.empty()) throw IoError("recording " + folder_.string() + ": " + error_);
}

std::size_t LinkRecorder::datagrams() const {
  const std::lock_guard lock(mutex_);
  return datagrams_;
}

std::size_t LinkRecorder::frames() const {
  const std::lock_guard lock(mutex_);
  return frames_;
}

std::size_t LinkRecorder::dropped() const {
  const std::lock_guard lock(mutex_);
  return dropped_;
}

// One pass over a recording: datagrams and camera frames merged in time order into the assembler.
struct LinkRecordingSource::Replay {
  Replay(const std::filesystem::path& folder, const RobotProfile& profile, std::shared_ptr<const RigCalibration> calibration,
         bool decode_images)
      : pcap(folder / kPcap, PcapReaderConfig{.ports = {profile.ports.lidar, profile.ports.position, profile.ports.nav}}),
        stream_path((folder / kStream).string()), ports(profile.ports), decode(decode_images), rig(std::move(calibration)) {
    stream.open(folder / kStream, std::ios::binary);  // absent: a recording without cameras
    assembler.set_rig(rig);
  }

  std::optional<CameraFrame> next_camera() {
    for (;;) {
      if (std::optional<StreamFrame> f = reader.next()) {
        if (f->type != StreamFrameType::kCameraJpeg) continue;
        if (auto c = decode_camera_frame(f->payload, diagnostics, stream_path)) return c;
        continue;
      }
      if (!stream.is_open() || !stream) return std::nullopt;
      std::vector<std::byte> chunk(1 << 20);
      stream.read(reinterpret_cast<char*>(chunk.data()), static_cast<std::streamsize>(chunk.size()));
      chunk.resize(static_cast<std::size_t>(stream.gcount()));
      if (chunk.empty()) return std::nullopt;
      reader.feed(chunk);
    }
  }

  // The next batch, or nothing at the end of the recording.
  std::optional<SensorBatch> next() {
    while (ready.empty()) {
      if (ended) return std::nullopt;
      if (!datagram_loaded) {
        if (const std::optional<UdpDatagram> d = pcap.next()) {
          datagram.assign(d->payload.begin(), d->payload.end());
          datagram_ns = d->capture_ns;
          datagram_port = d->dst_port;
          datagram_loaded = true;
        }
      }
      if (!camera_loaded) {
        try {
          camera = next_camera();
        } catch (const ParseError& e) {  // a damaged stream file: its later frames are lost
          diagnostics.warn(WarningKind::kBadRecord, stream_path + ": " + e.what());
          stream.close();
          camera.reset();
        }
        camera_loaded = true;
      }
      const bool camera_first = camera && (!datagram_loaded || camera->stamp_ns <= datagram_ns);
      if (camera_first) {
        CameraImage image{.camera_index = camera->camera_index, .stamp_ns = camera->stamp_ns, .bgr = {}};
        if (decode && camera->camera_index < static_cast<int>(rig->cameras.size())) {
          image.bgr = decode_camera_jpeg(camera->jpeg, rig->cameras[static_cast<std::size_t>(camera->camera_index)],
                                         images, stream_path);
        }
        if (decode && image.bgr.empty()) {
          assembler.on_malformed_frame(std::max(now, camera->stamp_ns));
        } else {
          assembler.on_camera(std::move(image), camera->sequence, camera->jpeg.size(), std::max(now, camera->stamp_ns));
        }
        now = std::max(now, camera->stamp_ns);
        camera_loaded = false;
      } else if (datagram_loaded) {
        now = std::max(now, datagram_ns);
        if (datagram_port == ports.lidar) assembler.on_lidar(datagram, datagram_ns);
        else if (datagram_port == ports.position) assembler.on_position(datagram, datagram_ns);
        else if (datagram_port == ports.nav) assembler.on_nav(datagram, datagram_ns);
        datagram_loaded = false;
      } else {
        ended = true;
        now = std::numeric_limits<std::int64_t>::max() / 2;  // every waiting sweep goes
      }
      for (SensorBatch& b : assembler.poll(now)) ready.push_back(std::move(b));
    }
    SensorBatch b = std::move(ready.front());
    ready.pop_front();
    return b;
  }

  PcapReader pcap;
  std::ifstream stream;
  std::string stream_path;
  LinkPorts ports;
  bool decode;
  std::shared_ptr<const RigCalibration> rig;
  RobotStreamReader reader;
  LiveBatchAssembler assembler;
  Diagnostics diagnostics;
  Diagnostics images;  // frames that did not decode (decoding passes only), since the last batch
  std::deque<SensorBatch> ready;
  std::vector<std::byte> datagram;
  std::int64_t datagram_ns = 0;
  std::uint16_t datagram_port = 0;
  bool datagram_loaded = false;
  std::optional<CameraFrame> camera;
  bool camera_loaded = false;
  bool ended = false;
  std::int64_t now = std::numeric_limits<std::int64_t>::min();
};

LinkRecordingSource::LinkRecordingSource(const std::filesystem::path& folder)
    : folder_(folder), profile_(read_robot_profile(folder / kProfile)),
      rig_(std::make_shared<const RigCalibration>(profile_.rig())) {
  Replay index(folder_, profile_, rig_, false);
  while (std::optional<SensorBatch> b = index.next()) {
    if (!stamps_.empty() && b->stamp_ns <= stamps_.back()) continue;  // as live: batches in time order
    stamps_.push_back(b->stamp_ns);
  }
  diagnostics_.merge(index.diagnostics);
  diagnostics_.merge(index.pcap.diagnostics());  // the capture's own: damaged records, foreign ports
  diagnostics_.merge(index.assembler.diagnostics());
  if (stamps_.empty()) throw Error(folder.string() + ": no LiDAR sweep in the recording");
}

LinkRecordingSource::~LinkRecordingSource() = default;

SensorBatch LinkRecordingSource::read(std::size_t i) {
  if (i >= stamps_.size()) throw Error(folder_.string() + ": batch " + std::to_string(i) + " is past the end");
  if (!replay_ || i < next_) {
    replay_ = std::make_unique<Replay>(folder_, profile_, rig_, true);
    next_ = 0;
  }
  for (;;) {
    std::optional<SensorBatch> b = replay_->next();
    if (!b) throw IoError(folder_.string() + ": batch " + std::to_string(i) + " is no longer where the index put it");
    if (b->stamp_ns < stamps_[next_]) continue;  // out of time order: not in the index
    if (next_ == played_) {
      diagnostics_.merge(replay_->images);
      ++played_;
    }
    replay_->images = {};
    if (next_++ == i) {
      b->index = i;
      return std::move(*b);
    }
  }
}

}  // namespace terrascope
