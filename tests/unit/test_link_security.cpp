// The link's authentication pieces, each against what it promises (docs/link-security.md): key
// files (mode 0600 from the first byte, never overwritten, refused when others may read them),
// HKDF (RFC 5869's own test vector), tags bound to key, direction and robot, the replay window,
// epochs that rise across restarts, and the stream's handshake — written as the attacks on each.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <sys/stat.h>

#include "core/base/error.hpp"
#include "core/link/datagram_seal.hpp"
#include "core/link/link_epoch.hpp"
#include "core/link/link_key.hpp"
#include "core/link/link_mac.hpp"
#include "core/link/replay_window.hpp"
#include "core/link/stream_session.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("terrascope_link_security_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

unsigned mode_of(const fs::path& p) {
  struct stat st {};
  EXPECT_EQ(::stat(p.c_str(), &st), 0);
  return st.st_mode & 07777U;
}

TEST(LinkKey, IsCreatedOwnerOnlyWhateverTheUmaskAndNeverOverwritten) {
  const fs::path dir = scratch("key");
  const mode_t old = ::umask(0);  // the most permissive umask: the file must still be 0600
  const std::vector<std::uint8_t> key = make_link_key();
  write_link_key(dir / "robot.key", key);
  ::umask(old);
  EXPECT_EQ(mode_of(dir / "robot.key"), 0600U);
  EXPECT_EQ(read_link_key(dir / "robot.key"), key);
  EXPECT_THROW(write_link_key(dir / "robot.key", make_link_key()), IoError);
  EXPECT_EQ(read_link_key(dir / "robot.key"), key);  // the first one stays
  std::size_t left = 0;
  for (const auto& e : fs::directory_iterator(dir)) left += e.path().filename() != "robot.key";
  EXPECT_EQ(left, 0U) << "a temporary file stayed behind";
}

TEST(LinkKey, AKeyOthersMayReadIsRefusedWithTheMend) {
  const fs::path dir = scratch("readable");
  write_link_key(dir / "robot.key", make_link_key());
  fs::permissions(dir / "robot.key", fs::perms::group_read | fs::perms::others_read, fs::perm_options::add);
  try {
    (void)read_link_key(dir / "robot.key");
    FAIL() << "a world-readable key was taken";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("mode 0644"), std::string::npos) << m;
    EXPECT_NE(m.find("chmod 600"), std::string::npos) << m;
  }
  // Too short, or not a file.
  std::ofstream(dir / "short.key") << "0123456789";
  fs::permissions(dir / "short.key", fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace);
  EXPECT_THROW((void)read_link_key(dir / "short.key"), ConfigError);
  EXPECT_THROW((void)read_link_key(dir), IoError);
  EXPECT_THROW((void)read_link_key(dir / "absent.key"), IoError);
}

std::vector<std::uint8_t> hex(const std::string& h) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2) out.push_back(static_cast<std::uint8_t>(std::stoi(h.substr(i, 2), nullptr, 16)));
  return out;
}

// RFC 5869, appendix A.1 (test case 1).
TEST(LinkMac, HkdfMatchesRfc5869) {
  const auto ikm = hex("0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b");
  const auto salt = hex("000102030405060708090a0b0c");
  const auto info = hex("f0f1f2f3f4f5f6f7f8f9");
  const auto okm = hkdf_sha256(ikm, std::as_bytes(std::span(salt)), std::as_bytes(std::span(info)), 42);
  EXPECT_EQ(okm, hex("3cb25f25faacd57a90434f64d0362f2a2d2d0a90cf1a5a4c5db02d56ecc4c5bf34007208d5b887185865"));
}

TEST(LinkMac, ATagVerifiesOnlyForItsKeyDirectionRobotAndBytes) {
  const std::vector<std::uint8_t> key(32, 7), other(32, 8);
  const std::string text = "a message";
  const auto m = as_bytes_of(text);
  const LinkMac a(key, LinkDirection::kRobotToOperator, "rover-7");
  const LinkTag t = a.tag({m});
  const auto tag = std::as_bytes(std::span(t));
  EXPECT_TRUE(a.verify({m}, tag));
  EXPECT_TRUE(LinkMac(a).verify({m}, tag));  // a copy is the same key
  EXPECT_FALSE(LinkMac(other, LinkDirection::kRobotToOperator, "rover-7").verify({m}, tag));
  EXPECT_FALSE(LinkMac(key, LinkDirection::kOperatorToRobot, "rover-7").verify({m}, tag));
  EXPECT_FALSE(LinkMac(key, LinkDirection::kRobotToOperator, "rover-8").verify({m}, tag));
  EXPECT_FALSE(a.verify({as_bytes_of("a messagf")}, tag));
  EXPECT_FALSE(a.verify({m}, tag.first(31)));
  // The parts are hashed as one string: how they are split does not matter, what they hold does.
  EXPECT_TRUE(a.verify({as_bytes_of("a mes"), as_bytes_of("sage")}, tag));
}

TEST(ReplayWindow, TakesReorderedCountersOnceAndRefusesRepeatsOldAndFarAheadOnes) {
  ReplayWindow w;
  const auto take = [&](std::uint64_t c) {
    const CounterVerdict v = w.check(c);
    if (v == CounterVerdict::kNew) w.take(c);
    return v;
  };
  EXPECT_EQ(take(100), CounterVerdict::kNew);  // a receiver that joins late starts anywhere
  EXPECT_EQ(take(102), CounterVerdict::kNew);
  EXPECT_EQ(take(101), CounterVerdict::kNew);  // reordered: taken
  EXPECT_EQ(take(101), CounterVerdict::kRepeated);
  EXPECT_EQ(take(102), CounterVerdict::kRepeated);
  EXPECT_EQ(take(102 + 63), CounterVerdict::kNew);
  EXPECT_EQ(take(102), CounterVerdict::kRepeated);  // 63 back: still known
  EXPECT_EQ(take(101), CounterVerdict::kTooOld);    // 64 back: too old to tell
  EXPECT_EQ(take(std::numeric_limits<std::uint64_t>::max()), CounterVerdict::kTooFarAhead);
  EXPECT_EQ(take(165 + kMaxCounterAdvance + 1), CounterVerdict::kTooFarAhead);
  EXPECT_EQ(take(0), CounterVerdict::kTooFarAhead);  // never sent
  EXPECT_EQ(take(166), CounterVerdict::kNew);        // the sender goes on as before
  EXPECT_EQ(take(166 + kMaxCounterAdvance), CounterVerdict::kNew);
}

TEST(DatagramGate, OpensOnlyTheRobotsCurrentSessionAndEachCounterOnce) {
  const std::vector<std::uint8_t> key(32, 3);
  const LinkMac robot(key, LinkDirection::kRobotToOperator, "rover-7");
  DatagramGate gate(robot, SealedStream::kNav);
  const std::vector<std::byte> message(112, std::byte{0x5a});
  const auto sealed = seal_datagram(robot, SealedStream::kNav, 10, 1, message);
  ASSERT_EQ(sealed.size(), 112U + kDatagramSealBytes);
  DatagramVerdict v{};
  EXPECT_FALSE(gate.open(sealed, v));
  EXPECT_EQ(v, DatagramVerdict::kNoSession);
  gate.set_epoch(10);
  const auto opened = gate.open(sealed, v);
  ASSERT_TRUE(opened);
  EXPECT_EQ(v, DatagramVerdict::kAccepted);
  EXPECT_TRUE(std::equal(opened->begin(), opened->end(), message.begin(), message.end()));
  EXPECT_FALSE(gate.open(sealed, v));
  EXPECT_EQ(v, DatagramVerdict::kReplayed);
  // The old session's datagrams, another stream's, another key's, one flipped bit.
  EXPECT_FALSE(gate.open(seal_datagram(robot, SealedStream::kNav, 9, 2, message), v));
  EXPECT_EQ(v, DatagramVerdict::kOtherSession);
  EXPECT_FALSE(gate.open(seal_datagram(robot, SealedStream::kLidar, 10, 3, message), v));
  EXPECT_EQ(v, DatagramVerdict::kForged);
  EXPECT_FALSE(gate.open(seal_datagram(LinkMac(std::vector<std::uint8_t>(32, 4), LinkDirection::kRobotToOperator, "rover-7"),
                                       SealedStream::kNav, 10, 4, message), v));
  EXPECT_EQ(v, DatagramVerdict::kForged);
  auto flipped = seal_datagram(robot, SealedStream::kNav, 10, 5, message);
  flipped[3] ^= std::byte{1};
  EXPECT_FALSE(gate.open(flipped, v));
  EXPECT_EQ(v, DatagramVerdict::kForged);
  EXPECT_FALSE(gate.open(std::span(sealed).first(40), v));
  EXPECT_EQ(v, DatagramVerdict::kMalformed);
  EXPECT_FALSE(gate.open(seal_datagram(robot, SealedStream::kNav, 10, std::numeric_limits<std::uint64_t>::max(), message), v));
  EXPECT_EQ(v, DatagramVerdict::kTooFarAhead);
  EXPECT_TRUE(gate.open(seal_datagram(robot, SealedStream::kNav, 10, 2, message), v));
  const DatagramGateCounts& c = gate.counts();
  EXPECT_EQ(c.accepted, 2U);
  EXPECT_EQ(c.refused(), 8U);
  EXPECT_EQ(c.forged, 3U);
}

TEST(LinkEpoch, RisesAcrossRestartsAndWhenItsStateIsLost) {
  const fs::path dir = scratch("epoch");
  std::int64_t now = 1'700'000'000'000'000'000;  // ns
  const auto clock = [&] { return now; };
  const LinkEpoch first = next_link_epoch(dir / "robot.epoch", clock);
  EXPECT_EQ(first.epoch, 1'700'000'000'000'000U);  // µs of the clock at a first start
  EXPECT_TRUE(first.warning.empty());
  EXPECT_EQ(next_link_epoch(dir / "robot.epoch", clock).epoch, first.epoch + 1);  // the same µs: still one more
  now -= 3'600'000'000'000;                                                        // the clock steps an hour back
  EXPECT_EQ(next_link_epoch(dir / "robot.epoch", clock).epoch, first.epoch + 2);
  std::ofstream(dir / "robot.epoch") << "not a number";
  now += 7'200'000'000'000;
  const LinkEpoch lost = next_link_epoch(dir / "robot.epoch", clock);
  EXPECT_GT(lost.epoch, first.epoch + 2);
  EXPECT_NE(lost.warning.find("holds no epoch"), std::string::npos) << lost.warning;
  EXPECT_THROW(next_link_epoch(dir / "no-such-folder" / "robot.epoch", clock), IoError);
}

// Both ends of a handshake in memory, as on a connection.
struct Connection {
  std::vector<std::uint8_t> key = std::vector<std::uint8_t>(32, 9);
  LinkKeys robot_keys{key, "rover-7"};
  RobotStreamReader robot_reads{RobotStreamReader::Mode::kLink}, operator_reads{RobotStreamReader::Mode::kLink};
  StreamFrame to_robot(const std::vector<std::byte>& bytes) {
    robot_reads.feed(bytes);
    return *robot_reads.next();
  }
  StreamFrame to_operator(const std::vector<std::byte>& bytes) {
    operator_reads.feed(bytes);
    return *operator_reads.next();
  }
};

TEST(StreamSession, BothEndsProveTheKeyAndEveryFrameAfterIsTagged) {
  Connection c;
  OperatorHandshake station(c.key, "", 5);
  RobotHandshake robot(c.robot_keys, 77);
  const auto welcome = robot.on_hello(c.to_robot(station.hello()));
  robot.on_auth(c.to_robot(station.on_welcome(c.to_operator(welcome))));
  EXPECT_EQ(station.robot_name(), "rover-7");
  EXPECT_EQ(station.transcript().robot_epoch, 77U);
  EXPECT_EQ(robot.transcript().operator_epoch, 5U);
  StreamSealer send = robot.robot_frames(), take = station.robot_frames();
  c.operator_reads.expect_tags();
  const std::string text = "[robot]";
  const auto first = send.seal(StreamFrameType::kProfile, as_bytes_of(text));
  EXPECT_NO_THROW(take.open(c.to_operator(first)));
  // The same frame again (a replay within the connection), or one altered, does not verify.
  EXPECT_THROW(take.open(c.to_operator(first)), AuthError);
  auto altered = send.seal(StreamFrameType::kStatus, std::vector<std::byte>(80));
  altered[20] ^= std::byte{1};
  EXPECT_THROW(take.open(c.to_operator(altered)), AuthError);
}

TEST(StreamSession, AWrongKeyAnotherRobotOrAReplayedWelcomeIsRefused) {
  Connection c;
  {  // a robot with another key: the operator refuses its welcome
    OperatorHandshake station(std::vector<std::uint8_t>(32, 1), "", 5);
    RobotHandshake robot(c.robot_keys, 77);
    EXPECT_THROW(station.on_welcome(c.to_operator(robot.on_hello(c.to_robot(station.hello())))), AuthError);
  }
  {  // a robot of the same key but not the profile's
    Connection d;
    OperatorHandshake station(d.key, "rover-8", 5);
    RobotHandshake robot(d.robot_keys, 77);
    EXPECT_THROW(station.on_welcome(d.to_operator(robot.on_hello(d.to_robot(station.hello())))), AuthError);
  }
  {  // a welcome recorded from one connection, played to the next: its tag covers the old nonce
    Connection d;
    OperatorHandshake first(d.key, "", 5), second(d.key, "", 5);
    RobotHandshake robot(d.robot_keys, 77);
    const auto welcome = robot.on_hello(d.to_robot(first.hello()));
    EXPECT_THROW(second.on_welcome(d.to_operator(welcome)), AuthError);
  }
  {  // a client without the key: its auth is refused, and the robot gives it no frames
    Connection d;
    OperatorHandshake rogue(std::vector<std::uint8_t>(32, 2), "", 5);
    RobotHandshake robot(d.robot_keys, 77);
    (void)robot.on_hello(d.to_robot(rogue.hello()));
    std::vector<std::byte> forged_auth = encode_stream_frame(StreamFrameType::kAuth, std::vector<std::byte>(32));
    EXPECT_THROW(robot.on_auth(d.to_robot(forged_auth)), AuthError);
    EXPECT_THROW((void)robot.robot_frames(), Error);
  }
}

}  // namespace
}  // namespace terrascope
