#include "core/link/live_batch_assembler.hpp"

#include <algorithm>
#include <cstring>

#include "core/link/nav_datagram.hpp"
#include "core/sensors/velodyne_packet.hpp"
#include "core/base/wire_bytes.hpp"

namespace terrascope {
namespace {

void heard_first(std::int64_t& first, std::int64_t now_ns) {
  if (first == 0) first = now_ns;
}

void heard(StreamHealth& s, RateMeter& rate, std::size_t bytes, std::int64_t now_ns) {
  ++s.received;
  s.bytes += bytes;
  s.last_seen_ns = now_ns;
  rate.add(now_ns);
}

constexpr std::int64_t kHoldNs = 20'000'000;  // a quiet LiDAR stream releases its held packets
constexpr std::int64_t kProfileWaitNs = 3'000'000'000;
constexpr std::int64_t kImageTooOldNs = 2'000'000'000;
constexpr std::int64_t kCameraSilenceNs = 2'000'000'000;  // a camera quiet this long is not waited for

}  // namespace

LiveBatchAssembler::LiveBatchAssembler(AssemblerConfig config)
    : config_(config), decoder_(config.decoder), rmc_(config.min_course_speed_mps) {}

void LiveBatchAssembler::on_lidar(std::span<const std::byte> datagram, std::int64_t receive_ns) {
  heard_first(first_heard_ns_, receive_ns);
  heard(health_.lidar, lidar_rate_, datagram.size(), receive_ns);
  if (datagram.size() != velodyne::kDataPacketBytes) {  // the decoder says what is wrong with it
    decode_lidar(datagram, receive_ns);
    return;
  }
  const auto us = wire::get<std::uint32_t>(datagram.data() + velodyne::kTimestampOffset);
  if (us >= velodyne::kMicrosecondsPerHour) {
    decode_lidar(datagram, receive_ns);
    return;
  }
  HeldPacket p{velodyne_packet_time_ns(us, receive_ns), receive_ns, {}};
  std::memcpy(p.bytes.data(), datagram.data(), p.bytes.size());
  health_.lidar.latency_ms = static_cast<double>(receive_ns - p.packet_ns) * 1e-6;
  // Back in time order, then to the decoder once enough later ones have come.
  const auto at = std::upper_bound(held_.begin(), held_.end(), p.packet_ns,
                                   [](std::int64_t t, const HeldPacket& h) { return t < h.packet_ns; });
  held_.insert(at, p);
  while (held_.size() > config_.reorder_depth) {
    decode_lidar(held_.front().bytes, held_.front().receive_ns);
    held_.erase(held_.begin());
  }
}

void LiveBatchAssembler::decode_lidar(std::span<const std::byte> datagram, std::int64_t receive_ns) {
  ++packets_in_sweep_;
  for (LidarSweep& s : decoder_.push(datagram, receive_ns, "live packet " + std::to_string(health_.lidar.received))) {
    if (s.firings.empty()) continue;
    pending_.push_back({std::move(s), packets_in_sweep_, receive_ns});
    packets_in_sweep_ = 0;
  }
  health_.lidar.lost = decoder_.stats().lost_packets;
  health_.lidar.rejected = decoder_.stats().rejected_packets;
}

void LiveBatchAssembler::on_position(std::span<const std::byte> datagram, std::int64_t receive_ns) {
  heard_first(first_heard_ns_, receive_ns);
  heard(health_.position, position_rate_, datagram.size(), receive_ns);
  const auto p = decode_position_packet(datagram, diagnostics_, "live position packet");
  if (!p) {
    ++health_.position.rejected;
    return;
  }
  std::optional<NavSample> n = rmc_.add(*p, receive_ns);
  if (!n) return;
  health_.position.latency_ms = static_cast<double>(receive_ns - n->stamp_ns) * 1e-6;
  if (!rmc_stands_in(receive_ns)) return;
  if (last_nav_datagram_ns_ != 0) {  // the stream went quiet: keep what a fix does not say as it last was
    n->alt_m = last_nav_.alt_m;
    n->roll_rad = last_nav_.roll_rad;
    n->pitch_rad = last_nav_.pitch_rad;
  }
  add_nav(*n);
}

void LiveBatchAssembler::on_nav(std::span<const std::byte> datagram, std::int64_t receive_ns) {
  heard_first(first_heard_ns_, receive_ns);
  heard(health_.nav, nav_rate_, datagram.size(), receive_ns);
  const std::optional<NavDatagram> d = decode_nav_datagram(datagram, diagnostics_, "live navigation");
  if (!d) {
    ++health_.nav.rejected;
    return;
  }
  const bool later = nav_.empty() || d->sample.stamp_ns > nav_.back().stamp_ns;
  if (last_nav_sequence_ && d->sequence <= *last_nav_sequence_) {
    if (!later) {  // a duplicate, or overtaken by a later one
      ++health_.nav.rejected;
      return;
    }
    last_nav_sequence_.reset();  // a later solution numbered lower: the robot started again
  }
  if (last_nav_sequence_) health_.nav.lost += d->sequence - *last_nav_sequence_ - 1;
  last_nav_sequence_ = d->sequence;
  last_nav_datagram_ns_ = receive_ns;
  last_nav_ = d->sample;
  health_.nav.latency_ms = static_cast<double>(receive_ns - d->sample.stamp_ns) * 1e-6;
  add_nav(d->sample);
}

bool LiveBatchAssembler::rmc_stands_in(std::int64_t now_ns) const {
  // Until a navigation stream has had the time to show itself, or once it has been quiet.
  const std::int64_t since = last_nav_datagram_ns_ != 0 ? last_nav_datagram_ns_ : first_heard_ns_;
  return now_ns - since >= config_.nav_silence_ns;
}

void LiveBatchAssembler::add_nav(const NavSample& n) {
  if (!nav_.empty() && n.stamp_ns <= nav_.back().stamp_ns) {
    diagnostics_.warn(WarningKind::kNonMonotonicTime, "live navigation: a sample not after the last one, dropped");
    return;
  }
  nav_.push_back(n);
  while (!nav_.empty() && nav_.front().stamp_ns < n.stamp_ns - config_.keep_nav_ns) nav_.pop_front();
}

void LiveBatchAssembler::on_camera(CameraImage image, std::uint32_t sequence, std::size_t bytes,
                                   std::int64_t receive_ns) {
  heard(health_.camera, camera_rate_, bytes, receive_ns);
  health_.camera.latency_ms = static_cast<double>(receive_ns - image.stamp_ns) * 1e-6;
  CameraTrack& track = cameras_[image.camera_index];
  if (track.seen) {
    if (sequence > track.last_sequence) health_.camera.lost += sequence - track.last_sequence - 1;
    if (image.stamp_ns > track.last_stamp_ns) track.period_ns = image.stamp_ns - track.last_stamp_ns;
  }
  track.seen = true;
  track.last_sequence = sequence;
  track.last_stamp_ns = std::max(track.last_stamp_ns, image.stamp_ns);
  track.last_receive_ns = receive_ns;
  if (image.stamp_ns <= last_batch_end_ns_) {
    // Its batch has gone (a busy link or robot): the next batch takes it — the pipeline finds
    // the pose of its time — unless it is older than the pipeline's recent trajectory.
    if (image.stamp_ns < last_batch_end_ns_ - kImageTooOldNs) {
      ++health_.images_too_old;
      return;
    }
    ++health_.images_late;
  }
  const auto at = std::upper_bound(images_.begin(), images_.end(), image.stamp_ns,
                                   [](std::int64_t t, const CameraImage& i) { return t < i.stamp_ns; });
  image_bytes_ += image.bgr.total() * image.bgr.elemSize();
  images_.insert(at, std::move(image));
  // Images wait for their sweep; without LiDAR no sweep comes. Within the budget, the oldest go.
  while (!images_.empty() && (images_.size() > config_.max_images_waiting || image_bytes_ > config_.max_image_bytes)) {
    image_bytes_ -= images_.front().bgr.total() * images_.front().bgr.elemSize();
    images_.pop_front();
    ++health_.images_over_budget;
  }
}

void LiveBatchAssembler::on_malformed_frame(std::int64_t receive_ns) {
  heard(health_.camera, camera_rate_, 0, receive_ns);
  ++health_.camera.rejected;
}

bool LiveBatchAssembler::ready(const PendingSweep& p, std::int64_t now_ns) const {
  if (now_ns - p.completed_ns >= config_.wait_ns) return true;
  const std::int64_t end = p.sweep.firings.back().stamp_ns;
  const bool nav_stream = !rmc_stands_in(now_ns);
  if (nav_stream && (nav_.empty() || nav_.back().stamp_ns < end + config_.nav_margin_ns)) return false;
  for (const auto& [index, track] : cameras_) {
    const bool alive = now_ns - track.last_receive_ns < kCameraSilenceNs;
    // A frame due within the sweep has not come yet.
    if (alive && track.period_ns > 0 && track.last_stamp_ns + track.period_ns <= end) return false;
  }
  return true;
}

SensorBatch LiveBatchAssembler::make_batch(PendingSweep p) {
  SensorBatch batch;
  batch.stamp_ns = p.sweep.stamp_ns;
  batch.packets = p.packets;
  batch.rig = rig_;
  const std::int64_t first_firing = p.sweep.firings.front().stamp_ns;
  const std::int64_t last_firing = p.sweep.firings.back().stamp_ns;
  // The samples within the sweep's margins — what a log's batch carries (the trajectory's
  // smoothing sees the same samples, so live and a recording register alike) — and, where
  // navigation comes slower than the margins, the nearest one beyond an end left uncovered.
  auto first = std::lower_bound(nav_.begin(), nav_.end(), first_firing - config_.nav_margin_ns,
                                [](const NavSample& n, std::int64_t t) { return n.stamp_ns < t; });
  if (first != nav_.begin() && (first == nav_.end() || first->stamp_ns > first_firing)) --first;
  // The sweep ends one firing period after its last firing (the next sweep's first).
  const std::size_t firings = p.sweep.firings.size();
  const std::int64_t period = firings > 1 ? last_firing - p.sweep.firings[firings - 2].stamp_ns : 0;
  auto last = std::upper_bound(nav_.begin(), nav_.end(), last_firing + period + config_.nav_margin_ns,
                               [](std::int64_t t, const NavSample& n) { return t < n.stamp_ns; });
  if (last != nav_.end() && (last == nav_.begin() || std::prev(last)->stamp_ns < last_firing)) ++last;
  batch.nav.assign(first, last);
  const std::int64_t images_end = p.sweep.firings.back().stamp_ns;
  while (!images_.empty() && images_.front().stamp_ns <= images_end) {
    image_bytes_ -= images_.front().bgr.total() * images_.front().bgr.elemSize();
    batch.images.push_back(std::move(images_.front()));
    images_.pop_front();
  }
  last_batch_end_ns_ = std::max(last_batch_end_ns_, images_end);
  batch.lidar = std::move(p.sweep);
  return batch;
}

std::vector<SensorBatch> LiveBatchAssembler::poll(std::int64_t now_ns) {
  // Packets held for reordering go on when the stream pauses.
  while (!held_.empty() && now_ns - held_.back().receive_ns >= kHoldNs) {
    decode_lidar(held_.front().bytes, held_.front().receive_ns);
    held_.erase(held_.begin());
  }
  std::vector<SensorBatch> out;
  while (!pending_.empty()) {
    if (!rig_) {
      // The profile comes on the stream, which may connect a moment after the first packets:
      // sweeps wait for it a while, then go unregistered (counted).
      if (now_ns - pending_.front().completed_ns < kProfileWaitNs) break;
      pending_.pop_front();
      ++health_.sweeps_without_profile;
      continue;
    }
    if (!ready(pending_.front(), now_ns)) break;
    PendingSweep p = std::move(pending_.front());
    pending_.pop_front();
    out.push_back(make_batch(std::move(p)));
  }
  return out;
}

LinkHealth LiveBatchAssembler::health(std::int64_t now_ns) const {
  LinkHealth h = health_;
  h.lidar.rate_hz = lidar_rate_.per_second(now_ns);
  h.position.rate_hz = position_rate_.per_second(now_ns);
  h.nav.rate_hz = nav_rate_.per_second(now_ns);
  h.camera.rate_hz = camera_rate_.per_second(now_ns);
  h.profile_received = rig_ != nullptr;
  return h;
}

}  // namespace terrascope
