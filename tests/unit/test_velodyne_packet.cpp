// Velodyne data and position packets: byte layout at hand-computed offsets, encode/decode
// round trips, and every validation failure as a counted warning naming field and offset.

#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "core/base/error.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {
namespace {

using Packet = std::array<std::byte, velodyne::kDataPacketBytes>;
using Blocks = std::array<DataBlock, velodyne::kBlocksPerPacket>;

std::string all_messages(const Diagnostics& d) {
  std::string s;
  for (const auto& m : d.messages()) s += m + "\n";
  return s;
}

unsigned byte(const Packet& p, std::size_t at) { return std::to_integer<unsigned>(p[at]); }

// Block b: azimuth 100·b + 7, channel c: distance 1000·b + c + 1, intensity 10·b + c.
Blocks sample_blocks() {
  Blocks blocks{};
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    blocks[b].azimuth_cdeg = static_cast<std::uint16_t>(100 * b + 7);
    for (std::size_t c = 0; c < blocks[b].channels.size(); ++c) {
      blocks[b].channels[c] = {static_cast<std::uint16_t>(1000 * b + c + 1), static_cast<std::uint8_t>(10 * b + c)};
    }
  }
  return blocks;
}

TEST(VelodynePacket, ByteLayoutAtHandComputedOffsets) {
  Blocks blocks = sample_blocks();
  blocks[2].channels[5] = {0xABCD, 0x42};
  blocks[11].azimuth_cdeg = 35999;  // 0x8C9F
  const Packet p = encode_hdl32e_packet(blocks, 0x01020304, ReturnMode::kStrongest);
  EXPECT_EQ(byte(p, 0), 0xFFu);  // block flag 0xEEFF, little-endian
  EXPECT_EQ(byte(p, 1), 0xEEu);
  EXPECT_EQ(byte(p, 2), 7u);  // block 0 azimuth 7
  EXPECT_EQ(byte(p, 3), 0u);
  EXPECT_EQ(byte(p, 100), 0xFFu);  // block 1 starts at 100
  EXPECT_EQ(byte(p, 102), 107u);
  // Block 2 channel 5: 200 + 4 + 5 × 3 = 219.
  EXPECT_EQ(byte(p, 219), 0xCDu);
  EXPECT_EQ(byte(p, 220), 0xABu);
  EXPECT_EQ(byte(p, 221), 0x42u);
  EXPECT_EQ(byte(p, 1102), 0x9Fu);  // block 11 azimuth at 1100 + 2
  EXPECT_EQ(byte(p, 1103), 0x8Cu);
  // Last channel of block 11 ends right before the timestamp: 1100 + 4 + 31 × 3 + 2 = 1199.
  EXPECT_EQ(byte(p, 1199), 11u * 10 + 31);
  EXPECT_EQ(byte(p, 1200), 0x04u);  // timestamp, little-endian
  EXPECT_EQ(byte(p, 1203), 0x01u);
  EXPECT_EQ(byte(p, 1204), 0x37u);  // strongest return
  EXPECT_EQ(byte(p, 1205), 0x21u);  // HDL-32E
}

TEST(VelodynePacket, EncodeDecodeRoundTripIsExact) {
  const Blocks blocks = sample_blocks();
  for (const auto model : {VelodyneModel::kHdl32e, VelodyneModel::kVlp16}) {
    for (const auto mode : {ReturnMode::kStrongest, ReturnMode::kLast, ReturnMode::kDual}) {
      const Packet p = encode_data_packet(blocks, 3'599'999'999U, mode, model);
      Diagnostics diag;
      const auto d = decode_data_packet(p, diag, "t");
      ASSERT_TRUE(d.has_value()) << all_messages(diag);
      EXPECT_EQ(d->model, model);
      EXPECT_EQ(d->return_mode, mode);
      EXPECT_EQ(d->timestamp_us, 3'599'999'999U);
      for (std::size_t b = 0; b < blocks.size(); ++b) {
        EXPECT_EQ(d->blocks[b].azimuth_cdeg, blocks[b].azimuth_cdeg);
        for (std::size_t c = 0; c < 32; ++c) {
          EXPECT_EQ(d->blocks[b].channels[c].distance_2mm, blocks[b].channels[c].distance_2mm);
          EXPECT_EQ(d->blocks[b].channels[c].intensity, blocks[b].channels[c].intensity);
        }
      }
    }
  }
}

TEST(VelodynePacket, ZeroFactoryBytesLeaveTheModelToTheDecoder) {
  Packet p = encode_hdl32e_packet(sample_blocks(), 5, ReturnMode::kStrongest);
  p[1204] = std::byte{0};
  p[1205] = std::byte{0};
  Diagnostics diag;
  const auto d = decode_data_packet(p, diag, "t");
  ASSERT_TRUE(d.has_value()) << all_messages(diag);
  EXPECT_FALSE(d->model.has_value());
  EXPECT_EQ(d->return_mode, ReturnMode::kStrongest);
}

struct BadPacketCase {
  const char* what;
  std::size_t offset;
  std::uint8_t value;
  const char* message;
};

TEST(VelodynePacket, EachBadFieldIsOneWarningNamingFieldAndOffset) {
  const BadPacketCase cases[] = {
      {"flag", 700, 0xFE, "block 7 flag 0xEEFE at offset 700 is not 0xEEFF"},
      {"flag high byte", 1101, 0xDD, "block 11 flag 0xDDFF at offset 1100"},
      {"azimuth", 303, 0x8D, "block 3 azimuth 36171 at offset 302 is not below 36000"},  // 0x8D4B
      {"timestamp", 1203, 0xFF, "at offset 1200 is not within the hour"},
      {"return mode", 1204, 0x40, "return mode byte 0x40 at offset 1204"},
      {"product id", 1205, 0x28, "product id byte 0x28 at offset 1205"},
  };
  Blocks blocks = sample_blocks();
  blocks[3].azimuth_cdeg = 0x1F4B;  // the high byte becomes 0x8D
  for (const auto& c : cases) {
    Packet p = encode_hdl32e_packet(blocks, 1000, ReturnMode::kStrongest);
    p[c.offset] = std::byte{c.value};
    Diagnostics diag;
    EXPECT_FALSE(decode_data_packet(p, diag, "cap.pcap frame 9").has_value()) << c.what;
    EXPECT_EQ(diag.count(WarningKind::kBadRecord), 1u) << c.what;
    const std::string msg = all_messages(diag);
    EXPECT_NE(msg.find("cap.pcap frame 9: "), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.message), std::string::npos) << c.what << " gave: " << msg;
  }
}

TEST(VelodynePacket, WrongLengthIsRejected) {
  const Packet p = encode_hdl32e_packet(sample_blocks(), 0, ReturnMode::kStrongest);
  for (const std::size_t n : {std::size_t{0}, std::size_t{1205}, std::size_t{512}}) {
    Diagnostics diag;
    EXPECT_FALSE(decode_data_packet(std::span(p).first(n), diag, "t").has_value());
    EXPECT_NE(all_messages(diag).find("data packet is " + std::to_string(n) + " bytes, not 1206"), std::string::npos);
  }
  std::vector<std::byte> longer(p.begin(), p.end());
  longer.push_back(std::byte{0});
  Diagnostics diag;
  EXPECT_FALSE(decode_data_packet(longer, diag, "t").has_value());
  EXPECT_EQ(diag.count(WarningKind::kBadRecord), 1u);
}

TEST(VelodynePacket, EncoderRejectsValuesThePacketCannotHold) {
  Blocks blocks = sample_blocks();
  EXPECT_THROW(encode_hdl32e_packet(blocks, 3'600'000'000U, ReturnMode::kStrongest), ConfigError);
  blocks[4].azimuth_cdeg = 36000;
  EXPECT_THROW(encode_hdl32e_packet(blocks, 0, ReturnMode::kStrongest), ConfigError);
}

RmcFix vlp16_fix() {
  RmcFix fix;
  fix.utc_ns = (16'821LL * 86'400 + 29'882) * 1'000'000'000;  // 2016-01-21 08:18:02
  fix.valid = true;
  fix.lat_deg = 36.82913093;
  fix.lon_deg = -2.4075715466667;
  fix.speed_mps = 0.0175;
  fix.course_deg = 212.5;
  return fix;
}

TEST(VelodynePacket, PositionPacketCarriesTheSentenceAtByte206) {
  // 18 min 2 s past the hour = 1,082,000,000 µs.
  const auto p = encode_position_packet(vlp16_fix(), 1'082'000'000U, PpsStatus::kLocked);
  ASSERT_EQ(p.size(), 512u);
  EXPECT_EQ(std::to_integer<unsigned>(p[198]), 1'082'000'000U & 0xFF);
  EXPECT_EQ(std::to_integer<unsigned>(p[201]), 1'082'000'000U >> 24);
  EXPECT_EQ(std::to_integer<unsigned>(p[202]), 2u);
  EXPECT_EQ(std::to_integer<unsigned>(p[205]), 0u);
  const std::string text(reinterpret_cast<const char*>(p.data()) + 206, 7);
  EXPECT_EQ(text, "$GPRMC,");
  EXPECT_EQ(std::to_integer<unsigned>(p[511]), 0u);  // NUL padding

  Diagnostics diag;
  const auto d = decode_position_packet(p, diag, "t");
  ASSERT_TRUE(d.has_value()) << all_messages(diag);
  EXPECT_EQ(d->timestamp_us, 1'082'000'000U);
  EXPECT_EQ(d->pps, PpsStatus::kLocked);
  ASSERT_TRUE(d->fix.has_value());
  EXPECT_EQ(d->fix->utc_ns, vlp16_fix().utc_ns);
  EXPECT_NEAR(d->fix->lat_deg, 36.82913093, 1e-9);
  EXPECT_NEAR(d->fix->lon_deg, -2.4075715466667, 1e-9);
}

TEST(VelodynePacket, PositionPacketWithoutGpsHasNoFixAndNoWarning) {
  std::array<std::byte, 512> p{};
  Diagnostics diag;
  const auto d = decode_position_packet(p, diag, "t");
  ASSERT_TRUE(d.has_value());
  EXPECT_FALSE(d->fix.has_value());
  EXPECT_EQ(d->pps, PpsStatus::kAbsent);
  EXPECT_EQ(diag.total(), 0u);
}

TEST(VelodynePacket, PositionPacketWithABadSentenceKeepsItsTimeAndWarns) {
  auto p = encode_position_packet(vlp16_fix(), 77, PpsStatus::kSynchronizing);
  p[206 + 20] = static_cast<std::byte>('7');  // a digit of the latitude changes: checksum fails
  Diagnostics diag;
  const auto d = decode_position_packet(p, diag, "vlp.pcap frame 3");
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->timestamp_us, 77u);
  EXPECT_FALSE(d->fix.has_value());
  EXPECT_EQ(diag.count(WarningKind::kBadChecksum), 1u);
  EXPECT_NE(all_messages(diag).find("vlp.pcap frame 3 offset 206: NMEA sentence checksum"), std::string::npos)
      << all_messages(diag);
}

TEST(VelodynePacket, BadPositionPacketsAreRejected) {
  const auto good = encode_position_packet(vlp16_fix(), 77);
  Diagnostics diag;
  EXPECT_FALSE(decode_position_packet(std::span(good).first(511), diag, "t").has_value());
  auto bad_pps = good;
  bad_pps[202] = std::byte{4};
  EXPECT_FALSE(decode_position_packet(bad_pps, diag, "t").has_value());
  auto bad_time = good;
  bad_time[201] = std::byte{0xFF};
  EXPECT_FALSE(decode_position_packet(bad_time, diag, "t").has_value());
  EXPECT_EQ(diag.count(WarningKind::kBadRecord), 3u);
  const std::string msg = all_messages(diag);
  EXPECT_NE(msg.find("position packet is 511 bytes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("PPS status byte 0x04 at offset 202"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at offset 198 is not within the hour"), std::string::npos) << msg;
}

}  // namespace
}  // namespace terrascope
