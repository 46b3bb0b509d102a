// The command channel on an injected clock: authentic, fresh, in-order commands drive; forged,
// replayed, out-of-order, stale and malformed ones are refused and counted; the dead man stops
// the vehicle 500 ms after the last valid command, and an emergency stop at once.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <openssl/evp.h>
#include <openssl/hmac.h>

#include "core/link/drive_command.hpp"
#include "core/base/error.hpp"

namespace terrascope {
namespace {

constexpr std::int64_t kMs = 1'000'000;
const std::vector<std::uint8_t> kKey = {'t', 'e', 's', 't', '-', 'k', 'e', 'y'};

struct Robot {
  std::int64_t now = 1'700'000'000LL * 1'000'000'000;  // 2023-11-14, ns since the Unix epoch
  CommandGate gate{kKey, [this] { return now; }};
};

DriveCommand command(std::uint64_t sequence, std::int64_t stamp_ns, float v = 1.5F, float w = -0.25F) {
  return {.sequence = sequence, .stamp_ns = stamp_ns, .linear_mps = v, .angular_radps = w, .emergency_stop = false};
}

TEST(DriveCommand, AnAuthenticFreshCommandDrivesWithItsValues) {
  Robot r;
  const auto d = encode_drive_command(command(1, r.now), kKey);
  EXPECT_EQ(r.gate.accept(d), CommandVerdict::kAccepted);
  ASSERT_TRUE(r.gate.current().has_value());
  EXPECT_EQ(r.gate.current()->linear_mps, 1.5F);
  EXPECT_EQ(r.gate.current()->angular_radps, -0.25F);
  EXPECT_EQ(r.gate.current()->sequence, 1U);
  EXPECT_EQ(r.gate.counts().accepted, 1U);
}

std::array<std::uint8_t, 32> hmac_sha256(std::span<const std::uint8_t> key, std::span<const std::uint8_t> data) {
  std::array<std::uint8_t, 32> mac{};
  unsigned int n = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data.data(), data.size(), mac.data(), &n);
  return mac;
}

// The layout of docs/command-channel.md, byte by byte; the MAC is HMAC-SHA256 (checked on
// RFC 4231's test case 2) over bytes 0–31.
TEST(DriveCommand, TheDatagramHasTheDocumentedLayoutAndMac) {
  const std::string jefe = "Jefe", what = "what do ya want for nothing?";
  const auto rfc = hmac_sha256(std::span(reinterpret_cast<const std::uint8_t*>(jefe.data()), jefe.size()),
                               std::span(reinterpret_cast<const std::uint8_t*>(what.data()), what.size()));
  const std::array<std::uint8_t, 32> expected = {0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24,
                                                 0x26, 0x08, 0x95, 0x75, 0xc7, 0x5a, 0x00, 0x3f, 0x08, 0x9d, 0x27,
                                                 0x39, 0x83, 0x9d, 0xec, 0x58, 0xb9, 0x64, 0xec, 0x38, 0x43};
  EXPECT_EQ(rfc, expected);

  DriveCommand c = command(0x0102030405060708ULL, 0x1112131415161718LL, 1.5F, -0.25F);
  c.emergency_stop = true;
  const auto d = encode_drive_command(c, kKey);
  const auto* b = reinterpret_cast<const std::uint8_t*>(d.data());
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b), 4), "TSDC");
  EXPECT_EQ(b[4], 1);  // version
  EXPECT_EQ(b[5], 1);  // flags: bit 0 emergency stop
  EXPECT_EQ(b[6], 0);
  EXPECT_EQ(b[7], 0);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(b[8 + i], 0x08 - i);   // sequence, little-endian
    EXPECT_EQ(b[16 + i], 0x18 - i);  // stamp, little-endian
  }
  const std::array<std::uint8_t, 4> one_and_a_half = {0x00, 0x00, 0xC0, 0x3F};     // IEEE 754 1.5f, LE
  const std::array<std::uint8_t, 4> minus_a_quarter = {0x00, 0x00, 0x80, 0xBE};  // −0.25f
  EXPECT_EQ(std::memcmp(b + 24, one_and_a_half.data(), 4), 0);
  EXPECT_EQ(std::memcmp(b + 28, minus_a_quarter.data(), 4), 0);
  const auto mac = hmac_sha256(kKey, std::span(b, 32));
  EXPECT_EQ(std::memcmp(b + 32, mac.data(), 32), 0);
}

TEST(DriveCommand, ForgedReplayedOutOfOrderStaleAndMalformedCommandsAreRefusedAndCounted) {
  Robot r;
  ASSERT_EQ(r.gate.accept(encode_drive_command(command(10, r.now), kKey)), CommandVerdict::kAccepted);
  // Forged: another key, or one flipped bit of the body or of the MAC.
  const std::vector<std::uint8_t> wrong = {'w', 'r', 'o', 'n', 'g'};
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(11, r.now), wrong)), CommandVerdict::kForged);
  auto tampered = encode_drive_command(command(11, r.now, 0.5F), kKey);
  tampered[24] ^= std::byte{0x01};  // the speed
  EXPECT_EQ(r.gate.accept(tampered), CommandVerdict::kForged);
  auto bad_mac = encode_drive_command(command(11, r.now), kKey);
  bad_mac[63] ^= std::byte{0x80};
  EXPECT_EQ(r.gate.accept(bad_mac), CommandVerdict::kForged);
  // Replayed: the accepted datagram again. Out of order: an older sequence number.
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(10, r.now), kKey)), CommandVerdict::kReplayed);
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(9, r.now), kKey)), CommandVerdict::kOutOfOrder);
  // Stale: stamped more than 250 ms before (or after) the robot's now.
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(12, r.now - 251 * kMs), kKey)), CommandVerdict::kStale);
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(13, r.now + 251 * kMs), kKey)), CommandVerdict::kStale);
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(14, r.now - 250 * kMs), kKey)), CommandVerdict::kAccepted);
  // Malformed: short, wrong magic, wrong version, a NaN speed (authentic, but not drivable).
  const auto good = encode_drive_command(command(15, r.now), kKey);
  EXPECT_EQ(r.gate.accept(std::span(good).first(63)), CommandVerdict::kMalformed);
  auto magic = good;
  magic[0] = std::byte{'X'};
  EXPECT_EQ(r.gate.accept(magic), CommandVerdict::kMalformed);
  auto version = good;
  version[4] = std::byte{2};
  EXPECT_EQ(r.gate.accept(version), CommandVerdict::kMalformed);
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(16, r.now, std::numeric_limits<float>::quiet_NaN()), kKey)),
            CommandVerdict::kMalformed);
  const CommandGateCounts& c = r.gate.counts();
  EXPECT_EQ(c.accepted, 2U);
  EXPECT_EQ(c.forged, 3U);
  EXPECT_EQ(c.replayed, 1U);
  EXPECT_EQ(c.out_of_order, 1U);
  EXPECT_EQ(c.stale, 2U);
  EXPECT_EQ(c.malformed, 4U);
  EXPECT_EQ(r.gate.current()->sequence, 14U);  // none of the refused ones changed what drives
}

TEST(DriveCommand, TheDeadManStopsTheVehicle500MsAfterTheLastValidCommand) {
  Robot r;
  EXPECT_FALSE(r.gate.current().has_value());  // nothing before the first command
  ASSERT_EQ(r.gate.accept(encode_drive_command(command(1, r.now), kKey)), CommandVerdict::kAccepted);
  r.now += 499 * kMs;
  EXPECT_TRUE(r.gate.current().has_value());
  // Refused commands do not keep it alive.
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(1, r.now), kKey)), CommandVerdict::kReplayed);
  r.now += 1 * kMs;
  EXPECT_FALSE(r.gate.current().has_value());  // 500 ms: stopped
  ASSERT_EQ(r.gate.accept(encode_drive_command(command(2, r.now), kKey)), CommandVerdict::kAccepted);
  EXPECT_TRUE(r.gate.current().has_value());  // a valid command drives again
}

TEST(DriveCommand, AnEmergencyStopStopsAtOnceUntilANewCommandReleasesIt) {
  Robot r;
  ASSERT_EQ(r.gate.accept(encode_drive_command(command(1, r.now), kKey)), CommandVerdict::kAccepted);
  DriveCommand stop = command(2, r.now);
  stop.emergency_stop = true;
  ASSERT_EQ(r.gate.accept(encode_drive_command(stop, kKey)), CommandVerdict::kAccepted);
  EXPECT_FALSE(r.gate.current().has_value());
  ASSERT_EQ(r.gate.accept(encode_drive_command(command(3, r.now), kKey)), CommandVerdict::kAccepted);
  EXPECT_TRUE(r.gate.current().has_value());
}

TEST(DriveCommand, AnEmptyKeyIsAConfigError) {
  EXPECT_THROW(encode_drive_command(command(1, 0), {}), ConfigError);
  EXPECT_THROW(CommandGate({}, [] { return std::int64_t{0}; }), ConfigError);
}

}  // namespace
}  // namespace terrascope
