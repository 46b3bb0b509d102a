// VelodyneDecoder on synthetic packet streams whose every number is worked out by hand:
// geometry, per-firing times, sweep cuts, VLP-16 interpolation, dual returns, packet loss.

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/error.hpp"
#include "core/sensors/velodyne_decoder.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {
namespace {

using Blocks = std::array<DataBlock, velodyne::kBlocksPerPacket>;

constexpr std::int64_t kUs = 1000;
constexpr std::int64_t kHourNs = 3'600'000'000'000;
// 2016-01-21 08:00:00 UTC: day 16,821 of the epoch, 8 h.
constexpr std::int64_t kHour8Ns = (16'821LL * 86'400 + 8 * 3600) * 1'000'000'000;

std::string all_messages(const Diagnostics& d) {
  std::string s;
  for (const auto& m : d.messages()) s += m + "\n";
  return s;
}

double azimuth_deg(const LidarPoint& p) {
  return std::atan2(-static_cast<double>(p.y_m), static_cast<double>(p.x_m)) * 180.0 / std::numbers::pi;
}
double elevation_deg(const LidarPoint& p) {
  return std::atan2(static_cast<double>(p.z_m), std::hypot(static_cast<double>(p.x_m), static_cast<double>(p.y_m))) *
         180.0 / std::numbers::pi;
}

// An HDL-32E packet whose block b fires at azimuth first + b·step (mod 360°), every channel
// returning `distance_2mm` (0: none).
std::array<std::byte, 1206> hdl_packet(int first_cdeg, int step_cdeg, std::uint32_t ts_us,
                                       std::uint16_t distance_2mm = 1000) {
  Blocks blocks{};
  for (int b = 0; b < 12; ++b) {
    auto& block = blocks[static_cast<std::size_t>(b)];
    block.azimuth_cdeg = static_cast<std::uint16_t>((first_cdeg + b * step_cdeg) % 36000);
    for (auto& c : block.channels) c = {distance_2mm, 100};
  }
  return encode_hdl32e_packet(blocks, ts_us, ReturnMode::kStrongest);
}

TEST(VelodyneDecoder, PointFormulaMatchesHandWorkedValues) {
  // Laser 0 of the HDL-32E (−30.67°) at 10 m, azimuth 90° (to the right):
  // x = 10·cos(30.67°)·cos 90° = 0, y = −10·cos(30.67°)·sin 90° = −8.601195, z = 10·sin(−30.67°) = −5.100926.
  const auto p = velodyne_point(10.0, std::numbers::pi / 2, -30.67 * std::numbers::pi / 180, 0.5F);
  EXPECT_NEAR(p.x_m, 0.0, 1e-6);
  EXPECT_NEAR(p.y_m, -8.601195, 1e-5);
  EXPECT_NEAR(p.z_m, -5.100926, 1e-5);
  EXPECT_FLOAT_EQ(p.intensity, 0.5F);
}

TEST(VelodyneDecoder, DecodesHandWorkedReturnsWithTheirFiringTimes) {
  Blocks blocks{};
  for (std::size_t b = 0; b < 12; ++b) blocks[b].azimuth_cdeg = static_cast<std::uint16_t>(4000 + 10 * b);
  blocks[0].azimuth_cdeg = 9000;
  blocks[0].channels[0] = {5000, 255};  // laser 0, 5000 × 2 mm = 10 m at 90°
  blocks[1].azimuth_cdeg = 4500;
  blocks[1].channels[15] = {2500, 51};  // laser 15 (0°), 5 m at 45°: x = 3.535534, y = −3.535534
  const auto packet = encode_hdl32e_packet(blocks, 1000, ReturnMode::kStrongest);

  VelodyneDecoder decoder;
  EXPECT_TRUE(decoder.push(packet, kHour8Ns + 5 * kUs).empty());
  const auto sweep = decoder.flush();
  ASSERT_TRUE(sweep.has_value());
  ASSERT_EQ(sweep->points.size(), 2u);
  EXPECT_NEAR(sweep->points[0].x_m, 0.0, 1e-5);
  EXPECT_NEAR(sweep->points[0].y_m, -8.601195, 1e-5);
  EXPECT_NEAR(sweep->points[0].z_m, -5.100926, 1e-5);
  EXPECT_FLOAT_EQ(sweep->points[0].intensity, 1.0F);
  EXPECT_NEAR(sweep->points[1].x_m, 3.535534, 1e-5);
  EXPECT_NEAR(sweep->points[1].y_m, -3.535534, 1e-5);
  EXPECT_NEAR(sweep->points[1].z_m, 0.0, 1e-6);
  EXPECT_FLOAT_EQ(sweep->points[1].intensity, 0.2F);
  // The packet's time is the first firing's, 1000 µs past 08:00; the next block 46.08 µs later.
  ASSERT_EQ(sweep->firings.size(), 2u);
  EXPECT_EQ(sweep->stamp_ns, kHour8Ns + 1000 * kUs);
  EXPECT_EQ(sweep->firings[0].stamp_ns, kHour8Ns + 1000 * kUs);
  EXPECT_EQ(sweep->firings[1].stamp_ns, kHour8Ns + 1000 * kUs + 46'080);
  EXPECT_EQ(sweep->firings[1].begin, 1u);
  EXPECT_EQ(sweep->firings[1].end, 2u);
  EXPECT_EQ(decoder.stats().firing_sequences, 12u);
  EXPECT_EQ(decoder.stats().laser_firings, 12u * 32);
  EXPECT_EQ(decoder.stats().returns, 2u);
  EXPECT_EQ(decoder.model(), VelodyneModel::kHdl32e);
}

TEST(VelodyneDecoder, PacketTimeTakesTheHourNearestTheCaptureTime) {
  // Captured 0.2 s after 08:00 but stamped 3599.9 s past an hour: the packet is from 07:59:59.9.
  EXPECT_EQ(velodyne_packet_time_ns(3'599'900'000U, kHour8Ns + 200'000 * kUs), kHour8Ns - 100'000 * kUs);
  // Captured 0.05 s before 09:00, stamped 0.1 s past an hour: 09:00:00.1.
  EXPECT_EQ(velodyne_packet_time_ns(100'000U, kHour8Ns + kHourNs - 50'000 * kUs), kHour8Ns + kHourNs + 100'000 * kUs);
  // A sensor clock 13 s behind the capture clock stays in the same hour.
  EXPECT_EQ(velodyne_packet_time_ns(835'374'683U, kHour8Ns + 848'284'089 * kUs), kHour8Ns + 835'374'683 * kUs);
}

TEST(VelodyneDecoder, SweepsAreCutWhereTheAzimuthWrapsAndTimesIncrease) {
  // 0.2° per firing: 1800 firings a turn. From 300.70° the azimuth reaches 360° at firing
  // k = ⌈(36000 − 30070) / 20⌉ = 297 (packet 24, block 9).
  VelodyneDecoder decoder;
  std::vector<LidarSweep> sweeps;
  for (int i = 0; i < 200; ++i) {
    const auto ts_us = static_cast<std::uint32_t>(std::llround(1000 + i * 552.96));
    for (auto& s : decoder.push(hdl_packet(30070 + i * 240, 20, ts_us), kHour8Ns)) sweeps.push_back(std::move(s));
  }
  ASSERT_EQ(sweeps.size(), 1u + 1u);  // the partial first turn, one full turn
  EXPECT_EQ(sweeps[0].firings.size(), 297u);
  EXPECT_EQ(sweeps[1].firings.size(), 1800u);
  EXPECT_EQ(sweeps[1].points.size(), 1800u * 32);
  // The full turn starts at firing 297 (azimuth 0.10°), 297 × 46.08 µs into the stream … give
  // or take the µs rounding of packet 24's timestamp.
  EXPECT_NEAR(azimuth_deg(sweeps[1].points[15]), 0.10, 1e-4);
  EXPECT_NEAR(static_cast<double>(sweeps[1].stamp_ns - (kHour8Ns + 1000 * kUs)), 297 * 46'080.0, 1000.0);
  const auto rest = decoder.flush();
  ASSERT_TRUE(rest.has_value());
  EXPECT_EQ(rest->firings.size(), 200u * 12 - 297 - 1800);
  EXPECT_EQ(decoder.stats().sweeps, 3u);
  EXPECT_EQ(decoder.stats().lost_packets, 0u);

  std::int64_t last_ns = 0;
  for (const auto& sweep : {sweeps[0], sweeps[1], *rest}) {
    std::uint32_t next_begin = 0;
    for (const auto& f : sweep.firings) {
      EXPECT_GT(f.stamp_ns, last_ns);
      EXPECT_EQ(f.begin, next_begin);
      EXPECT_EQ(f.end - f.begin, 32u);
      last_ns = f.stamp_ns;
      next_begin = f.end;
    }
    EXPECT_EQ(next_begin, sweep.points.size());
  }
  EXPECT_FALSE(decoder.flush().has_value());
}

TEST(VelodyneDecoder, Vlp16SecondSequenceIsInterpolatedAndTimed) {
  // 0.4° per block; laser 1 (+1°) in both sequences of every block at 10 m.
  Blocks blocks{};
  for (std::size_t b = 0; b < 12; ++b) {
    blocks[b].azimuth_cdeg = static_cast<std::uint16_t>(1000 + 40 * b);
    blocks[b].channels[1] = {5000, 0};
    blocks[b].channels[17] = {5000, 0};
  }
  VelodyneDecoder decoder;
  decoder.push(encode_data_packet(blocks, 2000, ReturnMode::kStrongest, VelodyneModel::kVlp16), kHour8Ns);
  const auto sweep = decoder.flush();
  ASSERT_TRUE(sweep.has_value());
  ASSERT_EQ(sweep->points.size(), 24u);
  ASSERT_EQ(sweep->firings.size(), 24u);
  for (std::size_t k = 0; k < 24; ++k) {
    // Sequence k: block k / 2 at 10.00° + 0.4°·(k / 2), the second half 0.2° further (block 11
    // takes block 10's step), 55.296 µs apart.
    EXPECT_NEAR(azimuth_deg(sweep->points[k]), 10.0 + 0.2 * static_cast<double>(k), 1e-4) << k;
    EXPECT_NEAR(elevation_deg(sweep->points[k]), 1.0, 1e-4) << k;
    EXPECT_EQ(sweep->firings[k].stamp_ns, kHour8Ns + 2000 * kUs + static_cast<std::int64_t>(k) * 55'296) << k;
  }
  EXPECT_EQ(decoder.stats().firing_sequences, 24u);
  EXPECT_EQ(decoder.stats().laser_firings, 24u * 16);
  EXPECT_EQ(decoder.model(), VelodyneModel::kVlp16);
}

TEST(VelodyneDecoder, Vlp16RingsFollowTheLaserIdTable) {
  Blocks blocks{};
  for (std::size_t b = 0; b < 12; ++b) {
    blocks[b].azimuth_cdeg = static_cast<std::uint16_t>(40 * b);
    for (auto& c : blocks[b].channels) c = {2500, 9};
  }
  VelodyneDecoder decoder;
  decoder.push(encode_data_packet(blocks, 0, ReturnMode::kStrongest, VelodyneModel::kVlp16), kHour8Ns);
  const auto sweep = decoder.flush();
  ASSERT_TRUE(sweep.has_value());
  ASSERT_EQ(sweep->points.size(), 12u * 32);
  const double table[16] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
  for (std::size_t i = 0; i < sweep->points.size(); ++i) {
    EXPECT_NEAR(elevation_deg(sweep->points[i]), table[i % 16], 1e-4) << i;
  }
}

TEST(VelodyneDecoder, DualReturnsAreEmittedOnceEach) {
  Blocks blocks{};
  for (std::size_t b = 0; b < 12; ++b) {
    blocks[b].azimuth_cdeg = static_cast<std::uint16_t>(500 + 20 * (b / 2));  // pairs share the azimuth
    const bool last = b % 2 == 0;
    blocks[b].channels[0] = last ? ChannelReturn{3000, 10} : ChannelReturn{2000, 200};  // two returns
    blocks[b].channels[1] = {4000, 50};                                                 // one return, sent twice
    blocks[b].channels[3] = last ? ChannelReturn{5000, 7} : ChannelReturn{0, 0};
  }
  VelodyneDecoder decoder;
  decoder.push(encode_hdl32e_packet(blocks, 0, ReturnMode::kDual), kHour8Ns);
  const auto sweep = decoder.flush();
  ASSERT_TRUE(sweep.has_value());
  // Per firing: channel 0 twice, channel 1 once, channel 3 once; 6 firings per packet.
  ASSERT_EQ(sweep->firings.size(), 6u);
  EXPECT_EQ(sweep->points.size(), 24u);
  EXPECT_EQ(decoder.stats().duplicate_returns, 6u);
  EXPECT_EQ(decoder.stats().firing_sequences, 6u);
  for (std::size_t f = 0; f < 6; ++f) {
    EXPECT_EQ(sweep->firings[f].stamp_ns, kHour8Ns + static_cast<std::int64_t>(f) * 46'080);
    EXPECT_EQ(sweep->firings[f].end - sweep->firings[f].begin, 4u);
    const LidarPoint& last0 = sweep->points[sweep->firings[f].begin];
    const LidarPoint& strongest0 = sweep->points[sweep->firings[f].begin + 1];
    EXPECT_NEAR(std::sqrt(last0.x_m * last0.x_m + last0.y_m * last0.y_m + last0.z_m * last0.z_m), 6.0, 1e-5);
    EXPECT_NEAR(
        std::sqrt(strongest0.x_m * strongest0.x_m + strongest0.y_m * strongest0.y_m + strongest0.z_m * strongest0.z_m),
        4.0, 1e-5);
  }
}

TEST(VelodyneDecoder, DualModePacketPeriodIsHalfTheSingle) {
  // A dual-return HDL-32E packet holds 6 firings: 276.48 µs. 829 µs is 3 periods: 2 lost.
  Blocks blocks{};
  VelodyneDecoder decoder;
  for (const std::uint32_t ts : {0U, 276U, 553U, 1382U}) {
    decoder.push(encode_hdl32e_packet(blocks, ts, ReturnMode::kDual), kHour8Ns);
  }
  EXPECT_EQ(decoder.stats().lost_packets, 2u);
  EXPECT_EQ(decoder.diagnostics().count(WarningKind::kPacketLoss), 1u);
}

TEST(VelodyneDecoder, DroppedPacketsAreCountedFromTimestampGaps) {
  VelodyneDecoder decoder;
  for (int i = 0; i < 100; ++i) {
    if (i == 10 || i == 11 || i == 12 || i == 50) continue;
    const auto ts_us = static_cast<std::uint32_t>(std::llround(i * 552.96));  // µs-rounded, as the sensor does
    decoder.push(hdl_packet(i * 240, 20, ts_us), kHour8Ns, "frame " + std::to_string(i + 1));
  }
  EXPECT_EQ(decoder.stats().packets, 96u);
  EXPECT_EQ(decoder.stats().lost_packets, 4u);
  EXPECT_EQ(decoder.diagnostics().count(WarningKind::kPacketLoss), 2u);
  const std::string msg = all_messages(decoder.diagnostics());
  EXPECT_NE(msg.find("frame 14: 2211 us after the previous packet, about 3 packet(s) lost"), std::string::npos) << msg;
  EXPECT_NE(msg.find("frame 52: 1106 us after the previous packet, about 1 packet(s) lost"), std::string::npos) << msg;
}

TEST(VelodyneDecoder, BadPacketsAreCountedAndSkipped) {
  VelodyneDecoder decoder;
  const auto good = hdl_packet(0, 20, 0);
  decoder.push(good, kHour8Ns);
  decoder.push(std::span(good).first(1205), kHour8Ns);
  auto bad_flag = hdl_packet(240, 20, 553);
  bad_flag[0] = std::byte{0};
  decoder.push(bad_flag, kHour8Ns);
  decoder.push(hdl_packet(240, 20, 553), INT64_MAX);
  decoder.push(hdl_packet(240, 20, 553), kHour8Ns, "x.pcap frame 5");
  EXPECT_EQ(decoder.stats().packets, 2u);
  EXPECT_EQ(decoder.stats().rejected_packets, 3u);
  EXPECT_EQ(decoder.diagnostics().count(WarningKind::kBadRecord), 3u);
  EXPECT_EQ(decoder.stats().lost_packets, 0u);
  const std::string msg = all_messages(decoder.diagnostics());
  EXPECT_NE(msg.find("packet 1: data packet is 1205 bytes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("packet 2: block 0 flag 0xEE00 at offset 0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("packet 3: capture time"), std::string::npos) << msg;
}

TEST(VelodyneDecoder, RepeatedTimeIsDroppedAndBackwardTimeEndsTheSweep) {
  VelodyneDecoder decoder;
  decoder.push(hdl_packet(0, 20, 10'000), kHour8Ns);
  decoder.push(hdl_packet(240, 20, 10'000), kHour8Ns);  // the same time again
  EXPECT_EQ(decoder.stats().rejected_packets, 1u);
  const auto sweeps = decoder.push(hdl_packet(480, 20, 5'000), kHour8Ns);  // 5 ms back
  ASSERT_EQ(sweeps.size(), 1u);
  EXPECT_EQ(sweeps[0].firings.size(), 12u);
  EXPECT_EQ(decoder.diagnostics().count(WarningKind::kNonMonotonicTime), 2u);
  EXPECT_EQ(decoder.stats().packets, 2u);
}

// Regression (fuzz_velodyne_packet): a packet stamped 100 µs after the previous one would put
// its firings between that packet's, so firing times went back inside a sweep.
TEST(VelodyneDecoder, PacketStartingBeforeThePreviousLastFiringIsDropped) {
  VelodyneDecoder decoder;
  decoder.push(hdl_packet(0, 20, 10'000), kHour8Ns);
  decoder.push(hdl_packet(240, 20, 10'100), kHour8Ns);  // last firing of the first: 10,506.88 µs
  decoder.push(hdl_packet(240, 20, 10'507), kHour8Ns);  // just after it: kept
  EXPECT_EQ(decoder.stats().packets, 2u);
  EXPECT_EQ(decoder.stats().rejected_packets, 1u);
  EXPECT_EQ(decoder.diagnostics().count(WarningKind::kNonMonotonicTime), 1u);
  EXPECT_NE(all_messages(decoder.diagnostics())
                .find("packet 1: starts 100 us after the previous packet, before its last firing"),
            std::string::npos)
      << all_messages(decoder.diagnostics());
  const auto sweep = decoder.flush();
  ASSERT_TRUE(sweep.has_value());
  for (std::size_t i = 1; i < sweep->firings.size(); ++i) {
    EXPECT_GT(sweep->firings[i].stamp_ns, sweep->firings[i - 1].stamp_ns);
  }
}

TEST(VelodyneDecoder, ZeroFactoryBytesUseTheConfiguredModel) {
  Blocks blocks{};
  for (std::size_t b = 0; b < 12; ++b) {
    blocks[b].azimuth_cdeg = static_cast<std::uint16_t>(40 * b);
    for (auto& c : blocks[b].channels) c = {2500, 9};
  }
  auto packet = encode_data_packet(blocks, 0, ReturnMode::kStrongest, VelodyneModel::kVlp16);
  packet[1204] = std::byte{0};
  packet[1205] = std::byte{0};
  VelodyneDecoder as_hdl;
  as_hdl.push(packet, kHour8Ns);
  EXPECT_EQ(as_hdl.flush()->firings.size(), 12u);
  VelodyneDecoder as_vlp({.fallback_model = VelodyneModel::kVlp16});
  as_vlp.push(packet, kHour8Ns);
  EXPECT_EQ(as_vlp.flush()->firings.size(), 24u);
  EXPECT_EQ(as_vlp.model(), VelodyneModel::kVlp16);
}

TEST(VelodyneDecoder, ASensorThatDoesNotTurnIsCutIntoBoundedSweeps) {
  VelodyneDecoder decoder({.max_sweep_firings = 24});
  std::vector<LidarSweep> sweeps;
  for (int i = 0; i < 3; ++i) {
    for (auto& s : decoder.push(hdl_packet(0, 0, static_cast<std::uint32_t>(553 * i)), kHour8Ns)) {
      sweeps.push_back(std::move(s));
    }
  }
  ASSERT_EQ(sweeps.size(), 1u);
  EXPECT_EQ(sweeps[0].firings.size(), 24u);
  EXPECT_EQ(decoder.flush()->firings.size(), 12u);
}

}  // namespace
}  // namespace terrascope
