#pragma once
// Recordings of the robot link (docs/robot-link.md, "Recordings"): a folder holding
//   profile.toml  the robot profile the link used;
//   link.pcap     every UDP datagram as received — Velodyne data (2368) and position (8308)
//                 packets and navigation datagrams, at their receive times: a standard
//                 capture that Velodyne's tools and Wireshark open;
//   stream.bin    the robot stream's whole frames as received (the documented framing:
//                 the profile, then camera frames), across reconnections.
// LinkRecorder writes one from the link's hooks (from any thread); LinkRecordingSource plays one
// back as a log: the same assembler as live, fed at the receive times, so a recording maps as
// the live session did.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "core/sensors/batch_source.hpp"
#include "core/link/live_batch_assembler.hpp"
#include "core/logs/pcap_writer.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/robot_stream.hpp"

namespace terrascope {

// True when `folder` holds a link recording (its profile.toml and link.pcap).
bool is_link_recording(const std::filesystem::path& folder);

// Writes on a thread of its own: datagram() and frame() only queue what they are given, so the
// link's receiving threads never wait for the disk. At most kMaxQueuedBytes wait; beyond that
// (a disk slower than the link) what comes is not recorded, counted, and named by close().
class LinkRecorder {
 public:
  static constexpr std::size_t kMaxQueuedBytes = 64U << 20;

  // Creates the folder and its files; IoError when it cannot. Without a profile, profile.toml
  // is written from the first profile frame recorded. The profile written never names a key file.
  LinkRecorder(const std::filesystem::path& folder, const std::optional<RobotProfile>& profile);
  ~LinkRecorder();
  LinkRecorder(const LinkRecorder&) = delete;
  LinkRecorder& operator=(const LinkRecorder&) = delete;

  void datagram(std::uint16_t port, std::int64_t receive_ns, std::span<const std::byte> payload);
  void frame(const StreamFrame& frame);
  // Writes what is queued, flushes and closes; IoError when the data did not reach the disk (a
  // full disk: what was written before stays readable) or some could not be queued.
  void close();

  std::size_t datagrams() const;  // written
  std::size_t frames() const;
  std::size_t dropped() const;    // not queued: the disk fell behind
  const std::filesystem::path& folder() const { return folder_; }

 private:
  struct Item {
    bool is_frame = false;
    std::uint16_t port = 0;
    std::int64_t receive_ns = 0;
    StreamFrameType type = StreamFrameType::kProfile;
    std::vector<std::byte> bytes;
  };
  void enqueue(Item item);
  void write_loop();
  void write(const Item& item);  // on the writer thread

  std::filesystem::path folder_;
  mutable std::mutex mutex_;  // guards the queue and the counts
  std::condition_variable wake_;
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;
  bool closing_ = false;
  std::size_t frames_ = 0, datagrams_ = 0, dropped_ = 0;
  std::string error_;  // the first write error, thrown by close()
  // The writer thread's alone.
  std::optional<PcapWriter> pcap_;
  std::ofstream stream_;
  bool profile_written_ = false;
  std::thread writer_;
};

class LinkRecordingSource final : public BatchSource {
 public:
  // Indexes the recording (its batches' times), without decoding images. IoError, ParseError
  // or ConfigError naming the file when it is not a readable recording.
  explicit LinkRecordingSource(const std::filesystem::path& folder);
  ~LinkRecordingSource() override;

  std::string name() const override { return folder_.filename().string(); }
  std::size_t size() const override { return stamps_.size(); }
  std::int64_t stamp_ns(std::size_t i) const override { return stamps_.at(i); }
  SensorBatch read(std::size_t i) override;  // in order it goes on; backwards it replays from the start
  std::shared_ptr<const RigCalibration> rig() const override { return rig_; }
  // The index's warnings (stream, capture, assembler), and those of the camera frames that did
  // not decode, from the batches read so far (each counted once, however often it is read).
  const Diagnostics& diagnostics() const override { return diagnostics_; }
  const RobotProfile& profile() const { return profile_; }

 private:
  struct Replay;
  std::filesystem::path folder_;
  RobotProfile profile_;
  std::shared_ptr<const RigCalibration> rig_;
  std::vector<std::int64_t> stamps_;
  Diagnostics diagnostics_;
  std::unique_ptr<Replay> replay_;
  std::size_t next_ = 0;
  std::size_t played_ = 0;  // batches read the first time: their image warnings are counted once
};

}  // namespace terrascope
