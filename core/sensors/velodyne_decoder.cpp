#include "core/sensors/velodyne_decoder.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "core/sensors/lidar_model.hpp"

namespace terrascope {
namespace {

constexpr std::int64_t kNsPerHour = 3'600'000'000'000;
constexpr std::int64_t kMaxCaptureNs = std::int64_t{1} << 61;  // keeps time differences within int64
constexpr std::uint16_t kHalfTurnCdeg = velodyne::kAzimuthUnitsPerTurn / 2;
// A VLP-16 block turns ~0.2° at 10 Hz (0.8° at 20 Hz); a larger step between blocks is not
// the rotation, so the second firing sequence takes the block's own azimuth.
constexpr int kMaxInterpolationStepCdeg = 200;
constexpr double kRadPerCdeg = std::numbers::pi / 18000.0;

// Cosine and sine of each laser's elevation.
struct Beam {
  double cos_elevation = 1.0;
  double sin_elevation = 0.0;
};

struct ModelGeometry {
  int sequences_per_block = 1;  // firing sequences in one data block
  std::size_t lasers = 32;      // channels per firing sequence
  std::int64_t sequence_period_ns = 0;
  std::array<Beam, velodyne::kChannelsPerBlock> beams{};  // by laser id
};

template <std::size_t N>
std::array<Beam, velodyne::kChannelsPerBlock> beams_of(const std::array<double, N>& elevations_deg) {
  std::array<Beam, velodyne::kChannelsPerBlock> beams{};
  for (std::size_t i = 0; i < N; ++i) {
    const double w = elevations_deg[i] * std::numbers::pi / 180.0;
    beams[i] = {std::cos(w), std::sin(w)};
  }
  return beams;
}

const ModelGeometry& geometry(VelodyneModel model) {
  static const ModelGeometry hdl32e{1, hdl32e::kLasers, 46'080, beams_of(hdl32e::kVerticalAnglesDeg)};
  static const ModelGeometry vlp16{2, vlp16::kLasers, 55'296, beams_of(vlp16::kVerticalAnglesDeg)};
  return model == VelodyneModel::kVlp16 ? vlp16 : hdl32e;
}

// Blocks per firing: dual mode sends each firing twice (last return, then strongest).
int blocks_per_firing(ReturnMode mode) { return mode == ReturnMode::kDual ? 2 : 1; }

std::int64_t packet_period_ns(VelodyneModel model, ReturnMode mode) {
  const ModelGeometry& g = geometry(model);
  const int sequences = velodyne::kBlocksPerPacket / blocks_per_firing(mode) * g.sequences_per_block;
  return sequences * g.sequence_period_ns;
}

// Azimuth step from block `a` to block `b` in 0.01°, turning clockwise.
int azimuth_step(std::uint16_t a, std::uint16_t b) {
  return (int{b} - int{a} + velodyne::kAzimuthUnitsPerTurn) % velodyne::kAzimuthUnitsPerTurn;
}

// The step to the next firing's block (the previous one's for the last firing), for the
// azimuth of a VLP-16's second firing sequence.
int step_to_next(const DecodedPacket& p, int block, int stride) {
  const int next = block + stride;
  const auto az = [&](int b) { return p.blocks[static_cast<std::size_t>(b)].azimuth_cdeg; };
  const int step = next < velodyne::kBlocksPerPacket ? azimuth_step(az(block), az(next))
                                                     : azimuth_step(az(block - stride), az(block));
  return step <= kMaxInterpolationStepCdeg ? step : 0;
}

// The formula of velodyne_point() with the trigonometry done once per firing and per laser.
LidarPoint point_from(double range_m, double cos_azimuth, double sin_azimuth, const Beam& beam, float intensity) {
  const double horizontal_m = range_m * beam.cos_elevation;
  return {static_cast<float>(horizontal_m * cos_azimuth), static_cast<float>(-horizontal_m * sin_azimuth),
          static_cast<float>(range_m * beam.sin_elevation), intensity};
}

bool same_return(const ChannelReturn& a, const ChannelReturn& b) {
  return a.distance_2mm == b.distance_2mm && a.intensity == b.intensity;
}

std::string packet_name(std::string_view where, std::size_t index) {
  return where.empty() ? "packet " + std::to_string(index) : std::string(where);
}

}  // namespace

struct VelodyneDecoder::Firing {
  const DataBlock* block = nullptr;    // its returns (the last returns in dual mode)
  const DataBlock* partner = nullptr;  // dual mode: the strongest returns of the same firing
  std::size_t first_channel = 0;
  std::uint16_t azimuth_cdeg = 0;
  std::int64_t stamp_ns = 0;
};

std::int64_t velodyne_packet_time_ns(std::uint32_t timestamp_us, std::int64_t capture_ns) {
  const std::int64_t hours = capture_ns >= 0 ? capture_ns / kNsPerHour : (capture_ns + 1) / kNsPerHour - 1;
  std::int64_t t = hours * kNsPerHour + std::int64_t{timestamp_us} * 1000;
  if (t - capture_ns > kNsPerHour / 2) {
    t -= kNsPerHour;
  } else if (capture_ns - t > kNsPerHour / 2) {
    t += kNsPerHour;
  }
  return t;
}

LidarPoint velodyne_point(double range_m, double azimuth_rad, double elevation_rad, float intensity) {
  return point_from(range_m, std::cos(azimuth_rad), std::sin(azimuth_rad),
                    {std::cos(elevation_rad), std::sin(elevation_rad)}, intensity);
}

VelodyneDecoder::VelodyneDecoder(VelodyneDecoderConfig config) : config_(config) {}

std::vector<LidarSweep> VelodyneDecoder::push(std::span<const std::byte> payload, std::int64_t capture_ns,
                                              std::string_view where) {
  const std::string name = packet_name(where, stats_.packets + stats_.rejected_packets);
  const auto packet = decode_data_packet(payload, diagnostics_, name);
  if (!packet) {
    ++stats_.rejected_packets;
  } else if (capture_ns > kMaxCaptureNs || capture_ns < -kMaxCaptureNs) {
    diagnostics_.warn(WarningKind::kBadRecord,
                      name + ": capture time " + std::to_string(capture_ns) + " ns is out of range");
    ++stats_.rejected_packets;
  } else {
    const VelodyneModel model = packet->model.value_or(config_.fallback_model);
    const std::int64_t packet_ns = velodyne_packet_time_ns(packet->timestamp_us, capture_ns);
    if (check_packet_time(packet_ns, packet_period_ns(model, packet->return_mode), name)) {
      model_ = model;
      ++stats_.packets;
      add_packet(*packet, model, packet_ns);
    } else {
      ++stats_.rejected_packets;
    }
  }
  return std::exchange(done_, {});
}

std::optional<LidarSweep> VelodyneDecoder::flush() {
  end_sweep();
  last_azimuth_cdeg_.reset();
  last_packet_ns_.reset();
  last_firing_ns_.reset();
  if (done_.empty()) return std::nullopt;
  LidarSweep sweep = std::move(done_.back());
  done_.clear();
  return sweep;
}

// Packet loss shows as a gap in the packet times. A packet that repeats the previous time, or
// starts before the previous packet's last firing, is dropped (firing times only increase);
// one that goes back in time ends the sweep (the sensor's clock was reset).
bool VelodyneDecoder::check_packet_time(std::int64_t packet_ns, std::int64_t period_ns, const std::string& where) {
  if (last_packet_ns_) {
    const std::int64_t gap_ns = packet_ns - *last_packet_ns_;
    if (gap_ns == 0) {
      diagnostics_.warn(WarningKind::kNonMonotonicTime, where + ": same timestamp as the previous packet, dropped");
      return false;
    }
    if (gap_ns > 0 && last_firing_ns_ && packet_ns <= *last_firing_ns_) {
      diagnostics_.warn(WarningKind::kNonMonotonicTime,
                        where + ": starts " + std::to_string(gap_ns / 1000) +
                            " us after the previous packet, before its last firing; dropped");
      return false;
    }
    if (gap_ns < 0 && -gap_ns <= config_.max_reorder_ns) {
      diagnostics_.warn(WarningKind::kNonMonotonicTime,
                        where + ": " + std::to_string(-gap_ns / 1000) + " us before the previous packet (out of order), dropped");
      return false;
    }
    if (gap_ns < 0) {
      diagnostics_.warn(WarningKind::kNonMonotonicTime,
                        where + ": timestamp " + std::to_string(-gap_ns / 1000) + " us before the previous packet");
      end_sweep();
      last_azimuth_cdeg_.reset();
    } else if (static_cast<double>(gap_ns) > config_.lost_gap_factor * static_cast<double>(period_ns)) {
      const auto lost =
          std::max<long long>(1, std::llround(static_cast<double>(gap_ns) / static_cast<double>(period_ns)) - 1);
      stats_.lost_packets += static_cast<std::size_t>(lost);
      diagnostics_.warn(WarningKind::kPacketLoss, where + ": " + std::to_string(gap_ns / 1000) +
                                                      " us after the previous packet, about " + std::to_string(lost) +
                                                      " packet(s) lost");
    }
  }
  last_packet_ns_ = packet_ns;
  return true;
}

void VelodyneDecoder::add_packet(const DecodedPacket& packet, VelodyneModel model, std::int64_t packet_ns) {
  const ModelGeometry& g = geometry(model);
  const int stride = blocks_per_firing(packet.return_mode);
  for (int b = 0; b < velodyne::kBlocksPerPacket; b += stride) {
    const DataBlock& block = packet.blocks[static_cast<std::size_t>(b)];
    const int step = g.sequences_per_block > 1 ? step_to_next(packet, b, stride) : 0;
    for (int s = 0; s < g.sequences_per_block; ++s) {
      Firing f;
      f.block = &block;
      f.partner = stride == 2 ? &packet.blocks[static_cast<std::size_t>(b) + 1] : nullptr;
      f.first_channel = static_cast<std::size_t>(s) * g.lasers;
      f.azimuth_cdeg = static_cast<std::uint16_t>((block.azimuth_cdeg + s * step / 2) % velodyne::kAzimuthUnitsPerTurn);
      f.stamp_ns = packet_ns + (b / stride * g.sequences_per_block + s) * g.sequence_period_ns;
      add_firing(f, model);
    }
  }
}

void VelodyneDecoder::add_firing(const Firing& f, VelodyneModel model) {
  // A new rotation starts where the azimuth falls back by more than half a turn.
  if (last_azimuth_cdeg_ && *last_azimuth_cdeg_ > f.azimuth_cdeg &&
      *last_azimuth_cdeg_ - f.azimuth_cdeg > kHalfTurnCdeg) {
    end_sweep();
  }
  if (sweep_firings_ >= config_.max_sweep_firings) end_sweep();
  last_azimuth_cdeg_ = f.azimuth_cdeg;
  last_firing_ns_ = f.stamp_ns;
  if (sweep_firings_++ == 0) sweep_.stamp_ns = f.stamp_ns;

  const ModelGeometry& g = geometry(model);
  const double azimuth_rad = f.azimuth_cdeg * kRadPerCdeg;
  const double cos_az = std::cos(azimuth_rad);
  const double sin_az = std::sin(azimuth_rad);
  const auto begin = static_cast<std::uint32_t>(sweep_.points.size());
  const auto add = [&](const ChannelReturn& r, const Beam& beam) {
    sweep_.points.push_back(point_from(r.distance_2mm * velodyne::kDistanceUnit_m, cos_az, sin_az, beam,
                                       static_cast<float>(r.intensity) / 255.0F));
  };
  for (std::size_t laser = 0; laser < g.lasers; ++laser) {
    const ChannelReturn& r = f.block->channels[f.first_channel + laser];
    if (r.distance_2mm != 0) add(r, g.beams[laser]);
    if (f.partner == nullptr) continue;
    const ChannelReturn& strongest = f.partner->channels[f.first_channel + laser];
    if (strongest.distance_2mm == 0) continue;
    if (same_return(strongest, r)) {
      ++stats_.duplicate_returns;
    } else {
      add(strongest, g.beams[laser]);
    }
  }
  const auto end = static_cast<std::uint32_t>(sweep_.points.size());
  if (end > begin) sweep_.firings.push_back({f.stamp_ns, begin, end});
  ++stats_.firing_sequences;
  stats_.laser_firings += g.lasers;
  stats_.returns += end - begin;
}

void VelodyneDecoder::end_sweep() {
  if (sweep_firings_ == 0) return;
  done_.push_back(std::exchange(sweep_, {}));
  sweep_firings_ = 0;
  ++stats_.sweeps;
}

}  // namespace terrascope
