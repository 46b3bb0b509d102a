// The command channel on an injected clock, written as attacks on it: authentic, fresh, in-order
// commands for the robot's session drive; forged, replayed, out-of-order, stale, malformed, other
// sessions' commands and sequences near 2^64 are refused and counted; the dead man stops the
// vehicle 500 ms after the last valid command, an emergency stop at once; a step back of the
// clocks, a restart of either end and a frozen UI leave it safe.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/kdf.h>

#include "core/base/error.hpp"
#include "core/link/command_sender.hpp"
#include "core/link/drive_command.hpp"

namespace terrascope {
namespace {

constexpr std::int64_t kMs = 1'000'000;
const std::string kKeyText = "0123456789abcdef-test-key";
const std::vector<std::uint8_t> kKey(kKeyText.begin(), kKeyText.end());
constexpr std::uint64_t kRobotEpoch = 1'700'000'000'123'456;
constexpr std::uint64_t kOperatorEpoch = 1'700'000'000'654'321;

LinkMac operator_mac(const std::vector<std::uint8_t>& key = kKey, const std::string& robot = "rover-7") {
  return LinkMac(key, LinkDirection::kOperatorToRobot, robot);
}

struct Robot {
  std::int64_t now = 1'700'000'000LL * 1'000'000'000;  // 2023-11-14, ns since the Unix epoch
  CommandGate gate{operator_mac(), kRobotEpoch, [this] { return now; }};
};

DriveCommand command(std::uint64_t sequence, std::int64_t stamp_ns, float v = 1.5F, float w = -0.25F) {
  return {.robot_epoch = kRobotEpoch, .operator_epoch = kOperatorEpoch, .sequence = sequence, .stamp_ns = stamp_ns,
          .linear_mps = v, .angular_radps = w, .emergency_stop = false};
}

std::array<std::byte, kDriveCommandBytes> sealed(const DriveCommand& c) { return encode_drive_command(c, operator_mac()); }

TEST(DriveCommand, AnAuthenticFreshCommandDrivesWithItsValues) {
  Robot r;
  EXPECT_EQ(r.gate.accept(sealed(command(1, r.now))), CommandVerdict::kAccepted);
  ASSERT_TRUE(r.gate.current().has_value());
  EXPECT_EQ(r.gate.current()->linear_mps, 1.5F);
  EXPECT_EQ(r.gate.current()->angular_radps, -0.25F);
  EXPECT_EQ(r.gate.current()->sequence, 1U);
  EXPECT_EQ(r.gate.counts().accepted, 1U);
}

// HKDF by OpenSSL's other interface (EVP_PKEY), HMAC by its one-shot function: the tag as
// docs/link-security.md defines it, worked out without the project's code.
std::array<std::uint8_t, 32> documented_tag(std::span<const std::uint8_t> key, std::uint8_t direction,
                                            const std::string& robot, std::span<const std::uint8_t> signed_bytes) {
  const std::string salt = "terrascope link v2";
  std::string info = "direction";
  info.push_back(static_cast<char>(direction));
  std::array<std::uint8_t, 32> derived{};
  std::size_t n = derived.size();
  EVP_PKEY_CTX* ctx = EVP_PKEY_CTX_new_id(EVP_PKEY_HKDF, nullptr);
  EXPECT_EQ(EVP_PKEY_derive_init(ctx), 1);
  EVP_PKEY_CTX_set_hkdf_md(ctx, EVP_sha256());
  EVP_PKEY_CTX_set1_hkdf_salt(ctx, reinterpret_cast<const unsigned char*>(salt.data()), static_cast<int>(salt.size()));
  EVP_PKEY_CTX_set1_hkdf_key(ctx, key.data(), static_cast<int>(key.size()));
  EVP_PKEY_CTX_add1_hkdf_info(ctx, reinterpret_cast<const unsigned char*>(info.data()), static_cast<int>(info.size()));
  EXPECT_EQ(EVP_PKEY_derive(ctx, derived.data(), &n), 1);
  EVP_PKEY_CTX_free(ctx);
  std::vector<std::uint8_t> message = {'T', 'S', 'L', '2', direction, static_cast<std::uint8_t>(robot.size()), 0};
  message.insert(message.end(), robot.begin(), robot.end());
  message.insert(message.end(), signed_bytes.begin(), signed_bytes.end());
  std::array<std::uint8_t, 32> mac{};
  unsigned int length = 0;
  HMAC(EVP_sha256(), derived.data(), static_cast<int>(derived.size()), message.data(), message.size(), mac.data(), &length);
  return mac;
}

// The layout of docs/command-channel.md, byte by byte, and its tag.
TEST(DriveCommand, TheDatagramHasTheDocumentedLayoutAndTag) {
  DriveCommand c = command(0x0102030405060708ULL, 0x1112131415161718LL, 1.5F, -0.25F);
  c.robot_epoch = 0x2122232425262728ULL;
  c.operator_epoch = 0x3132333435363738ULL;
  c.emergency_stop = true;
  const auto d = encode_drive_command(c, operator_mac());
  const auto* b = reinterpret_cast<const std::uint8_t*>(d.data());
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b), 4), "TSDC");
  EXPECT_EQ(b[4], 2);  // version
  EXPECT_EQ(b[5], 1);  // flags: bit 0 emergency stop
  EXPECT_EQ(b[6], 0);
  EXPECT_EQ(b[7], 0);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(b[8 + i], 0x28 - i);   // robot epoch, little-endian
    EXPECT_EQ(b[16 + i], 0x18 - i);  // stamp
    EXPECT_EQ(b[32 + i], 0x38 - i);  // operator epoch
    EXPECT_EQ(b[40 + i], 0x08 - i);  // sequence
  }
  const std::array<std::uint8_t, 4> one_and_a_half = {0x00, 0x00, 0xC0, 0x3F};     // IEEE 754 1.5f, LE
  const std::array<std::uint8_t, 4> minus_a_quarter = {0x00, 0x00, 0x80, 0xBE};  // −0.25f
  EXPECT_EQ(std::memcmp(b + 24, one_and_a_half.data(), 4), 0);
  EXPECT_EQ(std::memcmp(b + 28, minus_a_quarter.data(), 4), 0);
  // The tag: stream 4 (commands), the seal's epoch and sequence, then the 32-byte body.
  std::vector<std::uint8_t> covered = {4};
  covered.insert(covered.end(), b + 32, b + 48);
  covered.insert(covered.end(), b, b + 32);
  const auto tag = documented_tag(kKey, 2, "rover-7", covered);
  EXPECT_EQ(std::memcmp(b + 48, tag.data(), 32), 0);
}

TEST(DriveCommand, ForgedReplayedOutOfOrderStaleAndMalformedCommandsAreRefusedAndCounted) {
  Robot r;
  ASSERT_EQ(r.gate.accept(sealed(command(10, r.now))), CommandVerdict::kAccepted);
  // Forged: another key, another robot's name, the other direction, or one flipped bit.
  const std::vector<std::uint8_t> wrong(24, 'w');
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(11, r.now), operator_mac(wrong))), CommandVerdict::kForged);
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(11, r.now), operator_mac(kKey, "rover-8"))), CommandVerdict::kForged);
  EXPECT_EQ(r.gate.accept(encode_drive_command(command(11, r.now), LinkMac(kKey, LinkDirection::kRobotToOperator, "rover-7"))),
            CommandVerdict::kForged);
  auto tampered = sealed(command(11, r.now, 0.5F));
  tampered[24] ^= std::byte{0x01};  // the speed
  EXPECT_EQ(r.gate.accept(tampered), CommandVerdict::kForged);
  auto bad_tag = sealed(command(11, r.now));
  bad_tag[79] ^= std::byte{0x80};
  EXPECT_EQ(r.gate.accept(bad_tag), CommandVerdict::kForged);
  // Replayed: the accepted datagram again. Out of order: an older sequence number.
  EXPECT_EQ(r.gate.accept(sealed(command(10, r.now))), CommandVerdict::kReplayed);
  EXPECT_EQ(r.gate.accept(sealed(command(9, r.now))), CommandVerdict::kOutOfOrder);
  // Stale: stamped more than 250 ms before (or after) the robot's now.
  EXPECT_EQ(r.gate.accept(sealed(command(12, r.now - 251 * kMs))), CommandVerdict::kStale);
  EXPECT_EQ(r.gate.accept(sealed(command(13, r.now + 251 * kMs))), CommandVerdict::kStale);
  EXPECT_EQ(r.gate.accept(sealed(command(14, r.now - 250 * kMs))), CommandVerdict::kAccepted);
  // Malformed: short, wrong magic, wrong version, a NaN speed (authentic, but not drivable).
  const auto good = sealed(command(15, r.now));
  EXPECT_EQ(r.gate.accept(std::span(good).first(79)), CommandVerdict::kMalformed);
  auto magic = good;
  magic[0] = std::byte{'X'};
  EXPECT_EQ(r.gate.accept(magic), CommandVerdict::kMalformed);
  auto version = good;
  version[4] = std::byte{1};
  EXPECT_EQ(r.gate.accept(version), CommandVerdict::kMalformed);
  EXPECT_EQ(r.gate.accept(sealed(command(16, r.now, std::numeric_limits<float>::quiet_NaN()))), CommandVerdict::kMalformed);
  const CommandGateCounts& c = r.gate.counts();
  EXPECT_EQ(c.accepted, 2U);
  EXPECT_EQ(c.forged, 5U);
  EXPECT_EQ(c.replayed, 1U);
  EXPECT_EQ(c.out_of_order, 1U);
  EXPECT_EQ(c.stale, 2U);
  EXPECT_EQ(c.malformed, 4U);
  EXPECT_EQ(r.gate.current()->sequence, 14U);  // none of the refused ones changed what drives
}

// One authentic command with the largest sequence must not lock out every later one.
TEST(DriveCommand, ASequenceAt2To64Minus1IsRefusedAndTheOperatorDrivesOn) {
  Robot r;
  ASSERT_EQ(r.gate.accept(sealed(command(5, r.now))), CommandVerdict::kAccepted);
  EXPECT_EQ(r.gate.accept(sealed(command(std::numeric_limits<std::uint64_t>::max(), r.now))),
            CommandVerdict::kTooFarAhead);
  EXPECT_EQ(r.gate.accept(sealed(command(5 + (1ULL << 24) + 1, r.now))), CommandVerdict::kTooFarAhead);
  EXPECT_EQ(r.gate.accept(sealed(command(6, r.now))), CommandVerdict::kAccepted);
  EXPECT_EQ(r.gate.accept(sealed(command(6 + (1ULL << 24), r.now))), CommandVerdict::kAccepted);  // the most it may skip
  EXPECT_EQ(r.gate.counts().too_far_ahead, 2U);
}

// Sequences are counters, not the clock: when the clocks both ends follow step back (NTP), the
// commands after the step drive as before.
TEST(DriveCommand, AClockStepBackDoesNotLockTheOperatorOut) {
  Robot r;
  CommandSenderConfig config;
  config.robot = Endpoint{"127.0.0.1", 9};  // nobody listens: what matters is what tick() makes
  config.link_key = kKey;
  config.operator_epoch = kOperatorEpoch;
  config.session = [] { return std::optional<RobotSession>(RobotSession{"rover-7", kRobotEpoch}); };
  config.period = std::chrono::milliseconds(0);
  config.clock = [&] { return r.now; };
  CommandSender sender(config);
  sender.set(1.0F, 0.0F);
  const LinkMac mac = operator_mac();
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(r.gate.accept(encode_drive_command(*sender.tick(), mac)), CommandVerdict::kAccepted);
    r.now += 50 * kMs;
  }
  r.now -= 3'600'000 * kMs;  // an hour back
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(r.gate.accept(encode_drive_command(*sender.tick(), mac)), CommandVerdict::kAccepted);
    r.now += 50 * kMs;
  }
  EXPECT_EQ(r.gate.counts().accepted, 10U);
}

// Commands captured before the robot restarted are for its old session; those of an operator
// session that another (a restarted station) replaced are refused too.
TEST(DriveCommand, CommandsOfAnotherSessionAreRefused) {
  Robot r;
  const auto captured = sealed(command(1, r.now));
  ASSERT_EQ(r.gate.accept(captured), CommandVerdict::kAccepted);
  // The robot restarts within the 250 ms a stamp is good for: a new epoch, a new gate.
  r.now += 100 * kMs;
  CommandGate restarted(operator_mac(), kRobotEpoch + 1, [&] { return r.now; });
  EXPECT_EQ(restarted.accept(captured), CommandVerdict::kOtherSession);
  EXPECT_FALSE(restarted.current().has_value());
  DriveCommand next = command(1, r.now);
  next.robot_epoch = kRobotEpoch + 1;
  EXPECT_EQ(restarted.accept(sealed(next)), CommandVerdict::kAccepted);
  // The operator restarts: a later epoch, its sequence from 1 again; the old session's later
  // sequences are refused from then on.
  DriveCommand newer = next;
  newer.operator_epoch = kOperatorEpoch + 1;
  newer.sequence = 1;
  EXPECT_EQ(restarted.accept(sealed(newer)), CommandVerdict::kAccepted);
  DriveCommand older = next;
  older.sequence = 2;
  EXPECT_EQ(restarted.accept(sealed(older)), CommandVerdict::kOtherSession);
  EXPECT_EQ(restarted.counts().other_session, 2U);
  EXPECT_EQ(restarted.current()->operator_epoch, kOperatorEpoch + 1);
}

TEST(DriveCommand, TheDeadManStopsTheVehicle500MsAfterTheLastValidCommand) {
  Robot r;
  EXPECT_FALSE(r.gate.current().has_value());  // nothing before the first command
  ASSERT_EQ(r.gate.accept(sealed(command(1, r.now))), CommandVerdict::kAccepted);
  r.now += 499 * kMs;
  EXPECT_TRUE(r.gate.current().has_value());
  // Refused commands do not keep it alive.
  EXPECT_EQ(r.gate.accept(sealed(command(1, r.now))), CommandVerdict::kReplayed);
  r.now += 1 * kMs;
  EXPECT_FALSE(r.gate.current().has_value());  // 500 ms: stopped
  ASSERT_EQ(r.gate.accept(sealed(command(2, r.now))), CommandVerdict::kAccepted);
  EXPECT_TRUE(r.gate.current().has_value());  // a valid command drives again
}

TEST(DriveCommand, AnEmergencyStopStopsAtOnceUntilANewCommandReleasesIt) {
  Robot r;
  ASSERT_EQ(r.gate.accept(sealed(command(1, r.now))), CommandVerdict::kAccepted);
  DriveCommand stop = command(2, r.now);
  stop.emergency_stop = true;
  ASSERT_EQ(r.gate.accept(sealed(stop)), CommandVerdict::kAccepted);
  EXPECT_FALSE(r.gate.current().has_value());
  ASSERT_EQ(r.gate.accept(sealed(command(3, r.now))), CommandVerdict::kAccepted);
  EXPECT_TRUE(r.gate.current().has_value());
}

// The operator's sender, period by period on the injected clock, against the robot's gate.
struct Station {
  Robot robot;
  std::optional<RobotSession> session = RobotSession{"rover-7", kRobotEpoch};
  std::unique_ptr<CommandSender> sender;
  explicit Station(std::int64_t heartbeat_timeout_ns) {
    CommandSenderConfig c;
    c.robot = Endpoint{"127.0.0.1", 9};
    c.link_key = kKey;
    c.operator_epoch = kOperatorEpoch;
    c.session = [this] { return session; };
    c.period = std::chrono::milliseconds(0);
    c.clock = [this] { return robot.now; };
    c.heartbeat_timeout_ns = heartbeat_timeout_ns;
    sender = std::make_unique<CommandSender>(std::move(c));
  }
  // One 50 ms period: what the sender sends reaches the gate.
  void period() {
    if (const auto c = sender->tick()) robot.gate.accept(encode_drive_command(*c, operator_mac()));
    robot.now += 50 * kMs;
  }
};

// A frozen UI (no heartbeat) sends no driving command after 250 ms, and the robot's dead man
// stops it 500 ms after the last one: at most 750 ms after the UI froze.
TEST(DriveCommand, AFrozenUiStopsTheRobotByTheDeadMan) {
  Station s(250 * kMs);
  s.sender->set(1.0F, 0.0F);
  for (int i = 0; i < 10; ++i) {
    s.sender->heartbeat();
    s.period();
  }
  ASSERT_TRUE(s.robot.gate.current().has_value());
  const std::int64_t frozen_at = s.robot.now;
  const std::size_t accepted_before = s.robot.gate.counts().accepted;
  std::int64_t stopped_at = 0;
  for (int i = 0; i < 40 && stopped_at == 0; ++i) {  // the UI thread beats no more
    s.period();
    if (!s.robot.gate.current()) stopped_at = s.robot.now;
  }
  ASSERT_NE(stopped_at, 0) << "the robot still drives 2 s after the UI froze";
  EXPECT_LE(stopped_at - frozen_at, 800 * kMs);
  // What went after the freeze: the periods within the heartbeat's 250 ms, no more.
  EXPECT_LE(s.robot.gate.counts().accepted - accepted_before, 5U);
  EXPECT_GE(s.sender->counts().held_ui_silent, 5U);
  // The UI beats again: it drives again.
  s.sender->heartbeat();
  s.period();
  EXPECT_TRUE(s.robot.gate.current().has_value());
}

// An emergency stop goes whatever the UI does; nothing goes before the robot's session is known;
// a new session of the robot starts the sequence at 1.
TEST(DriveCommand, TheSenderStopsWithoutTheUiWaitsForTheSessionAndFollowsARestart) {
  Station s(250 * kMs);
  s.session.reset();
  s.period();
  EXPECT_EQ(s.sender->counts().held_no_session, 1U);
  s.session = RobotSession{"rover-7", kRobotEpoch};
  s.sender->set_emergency_stop(true);
  for (int i = 0; i < 10; ++i) s.period();  // no heartbeat at all
  EXPECT_TRUE(s.robot.gate.emergency_stopped());
  EXPECT_EQ(s.robot.gate.counts().accepted, 10U);
  s.session = RobotSession{"rover-7", kRobotEpoch + 1};
  const auto first = s.sender->tick();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->sequence, 1U);
  EXPECT_EQ(first->robot_epoch, kRobotEpoch + 1);
}

TEST(DriveCommand, AShortKeyIsAConfigError) {
  EXPECT_THROW(operator_mac(std::vector<std::uint8_t>(15, 'k')), ConfigError);
  EXPECT_THROW(LinkMac(kKey, LinkDirection::kOperatorToRobot, ""), ConfigError);
}

}  // namespace
}  // namespace terrascope
