#include "sim/sim_source.hpp"

#include <algorithm>
#include <cmath>

#include "sim/sim_camera.hpp"
#include "sim/sim_lidar.hpp"

namespace terrascope::sim {
namespace {

constexpr std::int64_t kPacketNs = 552'960;   // 12 firings
constexpr std::int64_t kFiringNs = 46'080;
constexpr double kFiringAzimuthCdeg = 16.5888;  // 360° · 10 Hz · 46.08 µs, in 0.01°
constexpr std::int64_t kHourNs = 3'600'000'000'000;

}  // namespace

SimSource::SimSource(SimConfig config, std::shared_ptr<const World> world)
    : config_(config),
      world_(world ? std::move(world) : std::make_shared<const World>(config.world)),
      rig_(std::make_shared<const RigCalibration>(make_sim_rig(config.rig))),
      world_frame_(config.anchor),
      nav_(config.nav, world_frame_, config.start_stamp_ns) {
  restart();
}

void SimSource::restart() {
  vehicle_ = std::make_unique<Vehicle>(world_->config(), Route(world_->layout().route_waypoints, config_.corner_radius_m),
                                       config_.vehicle, config_.start_stamp_ns);
  decoder_ = VelodyneDecoder{};
  pending_truth_.clear();
  next_packet_ = 0;
  next_batch_ = 0;
  next_sweep_start_ns_ = config_.start_stamp_ns;
}

std::size_t SimSource::size() const {
  return static_cast<std::size_t>(std::max(0.0, std::floor(config_.duration_s * 10.0 + 1e-9)));
}

std::int64_t SimSource::stamp_ns(std::size_t i) const {
  return config_.start_stamp_ns + static_cast<std::int64_t>(i) * 100'000'000;
}

SimPacket SimSource::make_packet() {
  SimPacket packet;
  packet.stamp_ns = config_.start_stamp_ns + next_packet_ * kPacketNs;
  vehicle_->advance_to(packet.stamp_ns + velodyne::kBlocksPerPacket * kFiringNs);
  std::array<Hdl32eFiring, velodyne::kBlocksPerPacket> blocks{};
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const std::int64_t n = next_packet_ * static_cast<std::int64_t>(blocks.size()) + static_cast<std::int64_t>(b);
    const std::int64_t t = packet.stamp_ns + static_cast<std::int64_t>(b) * kFiringNs;
    const auto az = static_cast<std::uint16_t>(std::llround(static_cast<double>(n) * kFiringAzimuthCdeg) % 36000);
    const SimFiring f = fire(*world_, vehicle_->T_world_imu(t) * rig_->T_imu_lidar, az, t);
    blocks[b].azimuth_cdeg = az;
    for (std::size_t l = 0; l < hdl32e::kLasers; ++l) {
      blocks[b].channels[l] = {f.distance_2mm[l], f.intensity[l]};
      if (f.distance_2mm[l] != 0) pending_truth_.push_back({f.label[l], f.true_point_m[l]});
    }
  }
  const auto us = static_cast<std::uint32_t>((packet.stamp_ns % kHourNs) / 1000);
  packet.payload = encode_hdl32e_packet(blocks, us, ReturnMode::kStrongest);
  ++next_packet_;
  return packet;
}

std::vector<NavSample> SimSource::nav_between(std::int64_t begin_ns, std::int64_t end_ns) const {
  std::vector<NavSample> out;
  for (std::int64_t k = nav_.sample_index_at_or_after(begin_ns); nav_.sample_time_ns(k) <= end_ns; ++k) {
    const std::int64_t t = nav_.sample_time_ns(k);
    // The velocity over the last 20 ms (what a GPS receiver's course is made of).
    const Eigen::Vector3d velocity = (vehicle_->T_world_imu(t).translation() - vehicle_->T_world_imu(t - 20'000'000).translation()) / 0.02;
    if (auto s = nav_.measure(k, vehicle_->T_world_imu(t), velocity)) out.push_back(*s);
  }
  return out;
}

std::vector<CameraImage> SimSource::images_between(std::int64_t begin_ns, std::int64_t end_ns) const {
  std::vector<CameraImage> out;
  if (!config_.render_cameras || config_.camera_rate_hz <= 0.0) return out;
  const auto period = static_cast<std::int64_t>(std::llround(1e9 / config_.camera_rate_hz));
  const std::int64_t first = (begin_ns - config_.start_stamp_ns + period - 1) / period;
  for (std::int64_t k = std::max<std::int64_t>(first, 0);; ++k) {
    const std::int64_t t = config_.start_stamp_ns + k * period;
    if (t >= end_ns) break;
    const Eigen::Isometry3d T_world_lidar = vehicle_->T_world_imu(t) * rig_->T_imu_lidar;
    for (std::size_t c = 0; c < rig_->cameras.size(); ++c) {
      out.push_back({static_cast<int>(c), t, render_camera(*world_, rig_->cameras[c], T_world_lidar, config_.render_threads)});
    }
  }
  return out;
}

SensorBatch SimSource::read(std::size_t i) {
  if (i < next_batch_) restart();
  SensorBatch batch;
  while (next_batch_ <= i) {
    packets_.clear();
    std::vector<LidarSweep> sweeps;
    while (sweeps.empty()) {
      packets_.push_back(make_packet());
      sweeps = decoder_.push(packets_.back().payload, packets_.back().stamp_ns);
    }
    LidarSweep& sweep = sweeps.front();
    truth_ = {};
    truth_.labels.reserve(sweep.points.size());
    truth_.points_m.reserve(sweep.points.size());
    for (std::size_t p = 0; p < sweep.points.size() && !pending_truth_.empty(); ++p) {
      truth_.labels.push_back(pending_truth_.front().label);
      truth_.points_m.push_back(pending_truth_.front().point_m);
      pending_truth_.pop_front();
    }
    const std::int64_t begin = next_sweep_start_ns_;
    const std::int64_t end = sweep.firings.empty() ? begin : sweep.firings.back().stamp_ns + kFiringNs;
    next_sweep_start_ns_ = end;
    if (next_batch_ == i) {
      batch.index = i;
      batch.stamp_ns = sweep.stamp_ns;
      batch.rig = rig_;
      const auto ahead_ns = static_cast<std::int64_t>(std::llround(config_.nav_lookahead_s * 1e9));
      vehicle_->advance_to(end + 20'000'000 + std::max<std::int64_t>(ahead_ns, 0));
      batch.nav = nav_between(begin - 10'000'000, end + 10'000'000);
      if (ahead_ns > 0) batch.nav_ahead = nav_between(end + 10'000'001, end + 10'000'000 + ahead_ns);
      batch.images = images_between(begin, end);
      truth_.glitches = nav_.glitches_between(begin, end);
      batch.lidar = std::move(sweep);
      batch.packets = packets_.size();
    }
    ++next_batch_;
  }
  return batch;
}

}  // namespace terrascope::sim
