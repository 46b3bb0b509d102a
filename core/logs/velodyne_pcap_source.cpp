#include "core/logs/velodyne_pcap_source.hpp"

#include <algorithm>

#include "core/logs/pcap_reader.hpp"
#include "core/sensors/rmc_navigation.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {

VelodynePcapSource::VelodynePcapSource(const std::filesystem::path& path, PcapSourceOptions options)
    : path_(path), options_(options), rig_(std::make_shared<RigCalibration>()) {
  PcapReader reader(path);
  VelodyneDecoder decoder(options_.decoder);
  std::size_t packet = 0;
  RmcNavigation rmc(options_.min_course_speed_mps);
  auto add_sweep = [&](const LidarSweep& s, std::size_t start) {
    if (!s.firings.empty()) sweeps_.push_back({s.firings.front().stamp_ns, start});
  };
  std::size_t current_start = 0;
  std::error_code size_error;
  const auto file_bytes = static_cast<double>(std::filesystem::file_size(path, size_error));
  double bytes_read = 0.0;
  std::size_t datagrams = 0;
  while (const std::optional<UdpDatagram> d = reader.next()) {
    // A record header, Ethernet, IPv4 and UDP headers around each payload.
    bytes_read += static_cast<double>(d->payload.size() + 16 + 14 + 20 + 8);
    if (options_.on_index_progress && ++datagrams % 64 == 0 && !size_error && file_bytes > 0) {
      options_.on_index_progress(std::min(1.0, bytes_read / file_bytes));
    }
    if (d->dst_port == velodyne::kPositionPort) {
      const auto p = decode_position_packet(d->payload, diagnostics_, path.string() + ": frame " + std::to_string(d->frame));
      if (!p) continue;
      const std::optional<NavSample> n = rmc.add(*p, d->capture_ns);
      if (n && (nav_.empty() || n->stamp_ns > nav_.back().stamp_ns)) nav_.push_back(*n);
      continue;
    }
    for (const LidarSweep& s : decoder.push(d->payload, d->capture_ns, "frame " + std::to_string(d->frame))) {
      add_sweep(s, current_start);
      // The next sweep began in this packet: decoding it again starts one packet earlier, so
      // the decoder sees the azimuth wrap wherever in the packet it falls.
      current_start = packet > 0 ? packet - 1 : 0;
    }
    ++packet;
  }
  if (const std::optional<LidarSweep> last = decoder.flush()) add_sweep(*last, current_start);
  if (options_.on_index_progress) options_.on_index_progress(1.0);
  model_ = decoder.model();
  data_packets_ = packet;
  diagnostics_.merge(decoder.diagnostics());
  if (sweeps_.empty()) throw Error(path.string() + ": no Velodyne sweep in the capture (no data packets on port 2368)");
}

SensorBatch VelodynePcapSource::read(std::size_t i) {
  const Sweep& want = sweeps_.at(i);
  // In order (playback), decoding goes on where the last read stopped; a jump restarts it at
  // the packet before the sweep.
  if (!reader_ || i != next_) {
    reader_ = std::make_unique<PcapReader>(path_);
    decoder_ = std::make_unique<VelodyneDecoder>(options_.decoder);
    packet_ = 0;
    pending_.clear();
    ended_ = false;
  }
  std::optional<LidarSweep> found;
  auto take = [&](std::vector<LidarSweep> sweeps) {
    for (LidarSweep& s : sweeps) {
      if (s.firings.empty() || s.firings.front().stamp_ns < want.stamp_ns) continue;  // an earlier one's tail
      if (!found && s.firings.front().stamp_ns == want.stamp_ns) {
        found = std::move(s);
      } else {
        pending_.push_back(std::move(s));
      }
    }
  };
  take(std::exchange(pending_, {}));
  while (!found && !ended_) {
    const std::optional<UdpDatagram> d = reader_->next();
    if (!d) {
      ended_ = true;
      if (std::optional<LidarSweep> last = decoder_->flush()) take({std::move(*last)});
      break;
    }
    if (d->dst_port != velodyne::kDataPort) continue;
    if (packet_++ < want.start_packet) continue;
    take(decoder_->push(d->payload, d->capture_ns));
  }
  if (!found) {
    reader_.reset();
    throw IoError(path_.string() + ": sweep " + std::to_string(i) + " is no longer where the index put it");
  }
  next_ = i + 1;
  SensorBatch batch;
  batch.index = i;
  batch.stamp_ns = want.stamp_ns;
  batch.lidar = std::move(*found);
  batch.rig = rig_;
  // From the packet the sweep begins in to the one the next begins in (the packet of a wrap
  // counts with the sweep it ends): the batches' counts add up to the capture's data packets.
  auto begins_in = [this](std::size_t k) { return k == 0 ? 0 : k < sweeps_.size() ? sweeps_[k].start_packet + 1 : data_packets_; };
  batch.packets = begins_in(i + 1) - begins_in(i);
  // The fixes around the sweep (a second either side: fixes come at 1 Hz or faster).
  const std::int64_t begin = batch.lidar.firings.front().stamp_ns - 1'000'000'000;
  const std::int64_t end = batch.lidar.firings.back().stamp_ns + 1'000'000'000;
  for (const NavSample& n : nav_) {
    if (n.stamp_ns >= begin && n.stamp_ns <= end) batch.nav.push_back(n);
  }
  return batch;
}

}  // namespace terrascope
