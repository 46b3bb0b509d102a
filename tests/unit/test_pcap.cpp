// pcap writer and reader: round trip, header bytes and checksums worked out by hand, and every
// kind of bad capture as a typed error or a counted warning naming the frame.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/base/error.hpp"
#include "core/logs/pcap_reader.hpp"
#include "core/logs/pcap_writer.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope {
namespace {

using Bytes = std::vector<std::byte>;

constexpr std::size_t kFileHeader = 24;
constexpr std::size_t kRecordHeader = 16;
constexpr std::size_t kUdpFrameOverhead = 14 + 20 + 8;     // Ethernet + IPv4 + UDP
constexpr std::int64_t kT0Ns = 1'453'364'282'708'714'123;  // 2016-01-21 08:18:02.708714123

std::string all_messages(const Diagnostics& d) {
  std::string s;
  for (const auto& m : d.messages()) s += m + "\n";
  return s;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

class TempFile {
 public:
  explicit TempFile(const std::string& stem)
      : path_(std::filesystem::temp_directory_path() /
              ("terrascope_" + stem + "_" + std::to_string(::getpid()) + ".pcap")) {}
  ~TempFile() { std::filesystem::remove(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

Bytes read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Bytes out(chars.size());
  std::transform(chars.begin(), chars.end(), out.begin(), [](char c) { return static_cast<std::byte>(c); });
  return out;
}

unsigned u8(const Bytes& b, std::size_t at) { return std::to_integer<unsigned>(b[at]); }
unsigned u16be(const Bytes& b, std::size_t at) { return u8(b, at) << 8 | u8(b, at + 1); }
void put_u32le(Bytes& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
}

// Folds a one's-complement sum; a correct header with its checksum sums to 0xFFFF.
unsigned folded_sum(const Bytes& b, std::size_t at, std::size_t n, unsigned sum = 0) {
  for (std::size_t i = 0; i < n; i += 2) sum += i + 1 < n ? u16be(b, at + i) : u8(b, at + i) << 8;
  while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
  return sum;
}

Bytes payload(std::size_t n, unsigned seed) {
  Bytes p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::byte>((i * 7 + seed) & 0xFF);
  return p;
}

struct Datagram {
  std::int64_t t_ns;
  std::uint16_t src_port;
  std::uint16_t dst_port;
  Bytes payload;
};

Bytes capture_bytes(const std::vector<Datagram>& datagrams, PcapWriterConfig config = {}) {
  TempFile file("capture");
  PcapWriter writer(file.path(), config);
  for (const auto& d : datagrams) writer.write_udp(d.t_ns, d.src_port, d.dst_port, d.payload);
  writer.close();
  return read_bytes(file.path());
}

// Offset of each record header in a classic pcap.
std::vector<std::size_t> record_offsets(const Bytes& b) {
  std::vector<std::size_t> at;
  for (std::size_t off = kFileHeader; off + kRecordHeader <= b.size();) {
    at.push_back(off);
    off += kRecordHeader + (u8(b, off + 8) | u8(b, off + 9) << 8 | u8(b, off + 10) << 16);
  }
  return at;
}

// A classic microsecond pcap of `frames` with link type `linktype`, 1 ms apart.
Bytes build_pcap(std::uint32_t linktype, const std::vector<Bytes>& frames) {
  Bytes b(kFileHeader);
  put_u32le(b, 0, 0xA1B2C3D4);
  put_u32le(b, 4, 2 | 4u << 16);  // version 2.4
  put_u32le(b, 16, 65535);
  put_u32le(b, 20, linktype);
  std::uint32_t usec = 0;
  for (const auto& f : frames) {
    const std::size_t at = b.size();
    b.resize(at + kRecordHeader);
    put_u32le(b, at, 1'453'364'282);
    put_u32le(b, at + 4, usec += 1000);
    put_u32le(b, at + 8, static_cast<std::uint32_t>(f.size()));
    put_u32le(b, at + 12, static_cast<std::uint32_t>(f.size()));
    b.insert(b.end(), f.begin(), f.end());
  }
  return b;
}

// A datagram with its own copy of the payload (the reader's span lasts until its next call).
struct ReadDatagram {
  UdpDatagram meta;
  Bytes payload;
};

std::vector<ReadDatagram> read_all(PcapReader& reader) {
  std::vector<ReadDatagram> out;
  while (auto d = reader.next()) out.push_back({*d, Bytes(d->payload.begin(), d->payload.end())});
  return out;
}

std::vector<Datagram> three_datagrams() {
  const auto data = encode_hdl32e_packet({}, 1000, ReturnMode::kStrongest);
  return {{kT0Ns, 2368, 2368, Bytes(data.begin(), data.end())},
          {kT0Ns + 1'327'000, 8308, 8308, payload(512, 1)},
          {kT0Ns + 2'000'000, 5000, 9999, payload(100, 2)}};
}

TEST(Pcap, WriterReaderRoundTrip) {
  const auto datagrams = three_datagrams();
  PcapReader reader = PcapReader::from_memory(capture_bytes(datagrams), "mem.pcap");
  const auto got = read_all(reader);
  ASSERT_EQ(got.size(), 2u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].meta.frame, i + 1);
    EXPECT_EQ(got[i].meta.capture_ns, datagrams[i].t_ns / 1000 * 1000);  // microsecond pcap truncates
    EXPECT_EQ(got[i].meta.src_port, datagrams[i].src_port);
    EXPECT_EQ(got[i].meta.dst_port, datagrams[i].dst_port);
    EXPECT_EQ(got[i].meta.src_ip, 0xC0A801C9u);  // 192.168.1.201
    EXPECT_EQ(got[i].meta.dst_ip, 0xFFFFFFFFu);
    ASSERT_EQ(got[i].payload.size(), datagrams[i].payload.size());
    EXPECT_TRUE(std::equal(got[i].payload.begin(), got[i].payload.end(), datagrams[i].payload.begin()));
  }
  // The third goes to a port that is not a Velodyne's.
  EXPECT_EQ(reader.frames_read(), 3u);
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kIgnoredPacket), 1u);
  EXPECT_TRUE(contains(all_messages(reader.diagnostics()), "mem.pcap frame 3: UDP port 9999 is not one of 2368, 8308"))
      << all_messages(reader.diagnostics());

  PcapReader any_port = PcapReader::from_memory(capture_bytes(datagrams), "mem.pcap", {.ports = {}});
  EXPECT_EQ(read_all(any_port).size(), 3u);
  EXPECT_EQ(any_port.diagnostics().total(), 0u);
}

TEST(Pcap, NanosecondCaptureKeepsNanoseconds) {
  const Bytes b = capture_bytes(three_datagrams(), {.nanosecond_timestamps = true});
  EXPECT_EQ(u8(b, 0), 0x4Du);  // magic 0xA1B23C4D, little-endian
  EXPECT_EQ(u8(b, 3), 0xA1u);
  PcapReader reader = PcapReader::from_memory(b, "ns.pcap");
  const auto first = reader.next();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->capture_ns, kT0Ns);
}

TEST(Pcap, WrittenHeadersAreTheStandardOnesWithCorrectChecksums) {
  const Bytes b = capture_bytes(three_datagrams());
  EXPECT_EQ(u8(b, 0), 0xD4u);  // magic 0xA1B2C3D4: microsecond timestamps
  EXPECT_EQ(u8(b, 20), 1u);    // LINKTYPE_ETHERNET
  const std::size_t frame = kFileHeader + kRecordHeader;
  EXPECT_EQ(u8(b, frame), 0xFFu);            // broadcast destination MAC
  EXPECT_EQ(u16be(b, frame + 12), 0x0800u);  // IPv4
  const std::size_t ip = frame + 14;
  EXPECT_EQ(u8(b, ip), 0x45u);
  EXPECT_EQ(u16be(b, ip + 2), 20u + 8 + 1206);  // 1234 = 0x04D2, as in the sensor's own frames
  EXPECT_EQ(u8(b, ip + 9), 17u);                // UDP
  // 4500 + 04D2 + 0000 + 4000 + 4011 + C0A8 + 01C9 + FFFF + FFFF = 0x38C52 → 0x8C55 → ~ = 0x73AA.
  EXPECT_EQ(u16be(b, ip + 10), 0x73AAu);
  EXPECT_EQ(folded_sum(b, ip, 20), 0xFFFFu);
  const std::size_t udp = ip + 20;
  EXPECT_EQ(u16be(b, udp + 4), 8u + 1206);
  // UDP checksum over the pseudo-header (addresses, protocol, length) and the datagram.
  const unsigned pseudo = folded_sum(b, ip + 12, 8) + 17 + (8 + 1206);
  EXPECT_EQ(folded_sum(b, udp, 8 + 1206, pseudo), 0xFFFFu);
  // The second datagram's IP id counts up.
  EXPECT_EQ(u16be(b, record_offsets(b)[1] + kRecordHeader + 14 + 4), 1u);
}

TEST(Pcap, FileCutMidRecordEndsWithAWarning) {
  const Bytes whole = capture_bytes(three_datagrams());
  const auto records = record_offsets(whole);
  ASSERT_EQ(records.size(), 3u);
  for (const std::size_t cut : {records[1] + kRecordHeader + 100, records[1] + 8}) {
    Bytes b(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(cut));
    PcapReader reader = PcapReader::from_memory(b, "cut.pcap", {.ports = {}});
    EXPECT_EQ(read_all(reader).size(), 1u) << cut;
    EXPECT_FALSE(reader.next().has_value());
    EXPECT_EQ(reader.diagnostics().count(WarningKind::kTruncated), 1u) << cut;
    EXPECT_TRUE(contains(all_messages(reader.diagnostics()), "cut.pcap after frame 1: "))
        << all_messages(reader.diagnostics());
  }
  // Cut exactly between records: a clean end.
  PcapReader clean = PcapReader::from_memory(
      Bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(records[2])), "two.pcap", {.ports = {}});
  EXPECT_EQ(read_all(clean).size(), 2u);
  EXPECT_EQ(clean.diagnostics().total(), 0u);
}

TEST(Pcap, FramesThatAreNotOurDatagramsAreSkippedAndCounted) {
  std::vector<Datagram> datagrams;
  for (int i = 0; i < 7; ++i)
    datagrams.push_back(
        {kT0Ns + i * 1'000'000, 2368, i == 6 ? std::uint16_t{9999} : std::uint16_t{2368}, payload(64, 3)});
  Bytes b = capture_bytes(datagrams);
  const auto rec = record_offsets(b);
  const auto frame = [&](int i) { return rec[static_cast<std::size_t>(i)] + kRecordHeader; };
  b[frame(0) + 12] = std::byte{0x86};  // EtherType 0x86DD: IPv6
  b[frame(0) + 13] = std::byte{0xDD};
  b[frame(1) + 14 + 9] = std::byte{6};                      // TCP
  b[frame(2) + 14 + 6] = std::byte{0x20};                   // more fragments
  put_u32le(b, rec[3] + 12, 64 + kUdpFrameOverhead + 100);  // original length > captured length
  b[frame(5) + 14 + 20 + 4] = std::byte{0x01};              // UDP length 0x0148 = 328 > 72 bytes of IP payload

  PcapReader reader = PcapReader::from_memory(b, "mixed.pcap");
  const auto got = read_all(reader);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].meta.frame, 5u);
  const Diagnostics& d = reader.diagnostics();
  EXPECT_EQ(d.count(WarningKind::kIgnoredPacket), 4u);
  EXPECT_EQ(d.count(WarningKind::kTruncated), 2u);
  const std::string msg = all_messages(d);
  EXPECT_TRUE(contains(msg, "mixed.pcap frame 1: not IPv4 (EtherType 0x86DD)")) << msg;
  EXPECT_TRUE(contains(msg, "mixed.pcap frame 2: IP protocol 6 is not UDP")) << msg;
  EXPECT_TRUE(contains(msg, "mixed.pcap frame 3: IPv4 fragment")) << msg;
  EXPECT_TRUE(contains(msg, "mixed.pcap frame 4: only 106 of 206 bytes captured")) << msg;
  EXPECT_TRUE(contains(msg, "mixed.pcap frame 6: UDP length 328 does not fit the 72 bytes")) << msg;
  EXPECT_TRUE(contains(msg, "mixed.pcap frame 7: UDP port 9999")) << msg;
}

TEST(Pcap, RawIpLinuxCookedAndVlanTaggedCapturesAreRead) {
  const Bytes eth = capture_bytes({{kT0Ns, 2368, 2368, payload(40, 4)}});
  const Bytes frame(eth.begin() + kFileHeader + kRecordHeader, eth.end());
  const Bytes ip(frame.begin() + 14, frame.end());
  Bytes sll(16);
  sll[14] = std::byte{0x08};  // protocol 0x0800 at byte 14
  sll.insert(sll.end(), ip.begin(), ip.end());
  Bytes sll2(20);
  sll2[0] = std::byte{0x08};  // protocol 0x0800 at byte 0
  sll2.insert(sll2.end(), ip.begin(), ip.end());
  Bytes vlan(frame.begin(), frame.begin() + 12);
  for (const unsigned v : {0x81u, 0x00u, 0x00u, 0x05u}) vlan.push_back(static_cast<std::byte>(v));  // 802.1Q, VLAN 5
  vlan.insert(vlan.end(), frame.begin() + 12, frame.end());

  const struct {
    std::uint32_t linktype;
    Bytes frame;
  } cases[] = {{101, ip}, {228, ip}, {113, sll}, {276, sll2}, {1, vlan}};
  for (const auto& c : cases) {
    PcapReader reader = PcapReader::from_memory(build_pcap(c.linktype, {c.frame}), "link.pcap");
    const auto got = read_all(reader);
    ASSERT_EQ(got.size(), 1u) << c.linktype << ": " << all_messages(reader.diagnostics());
    EXPECT_EQ(got[0].payload.size(), 40u);
    EXPECT_EQ(got[0].meta.capture_ns, 1'453'364'282'001'000'000);
  }
  EXPECT_THROW(PcapReader::from_memory(build_pcap(105, {frame}), "wifi.pcap"), ParseError);  // 802.11
}

TEST(Pcap, TooShortFramesAreTruncationWarnings) {
  PcapReader reader = PcapReader::from_memory(build_pcap(1, {Bytes(10), Bytes(30)}), "short.pcap");
  EXPECT_FALSE(reader.next().has_value());
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kTruncated), 1u);      // 10 bytes: no Ethernet header
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kIgnoredPacket), 1u);  // EtherType 0
}

TEST(Pcap, OpenErrorsAreIoErrorsNamingTheFile) {
  const auto missing = std::filesystem::temp_directory_path() / "terrascope_no_such_capture.pcap";
  try {
    PcapReader reader(missing);
    FAIL() << "opened a missing file";
  } catch (const IoError& e) {
    EXPECT_TRUE(contains(e.what(), missing.string())) << e.what();
  }
  TempFile text("text");
  std::ofstream(text.path()) << "this is not a capture\n";
  EXPECT_THROW(PcapReader reader(text.path()), IoError);
  EXPECT_THROW(PcapReader::from_memory({}, "empty.pcap"), IoError);
  try {
    PcapReader::from_memory(payload(10, 0), "garbage.pcap");
    FAIL() << "opened garbage";
  } catch (const IoError& e) {
    EXPECT_TRUE(contains(e.what(), "garbage.pcap")) << e.what();
  }
}

TEST(Pcap, WriterErrorsAreTyped) {
  try {
    PcapWriter writer("/nonexistent_terrascope_dir/out.pcap");
    FAIL() << "created a file in a missing folder";
  } catch (const IoError& e) {
    EXPECT_TRUE(contains(e.what(), "/nonexistent_terrascope_dir/out.pcap")) << e.what();
  }
  TempFile file("bad_args");
  PcapWriter writer(file.path());
  EXPECT_THROW(writer.write_udp(-1, 1, 2, payload(8, 0)), ConfigError);
  EXPECT_THROW(writer.write_udp(0, 1, 2, payload(PcapWriter::kMaxPayloadBytes + 1, 0)), ConfigError);
  writer.close();
  EXPECT_THROW(writer.write_udp(0, 1, 2, payload(8, 0)), IoError);
}

TEST(Pcap, DiskFullIsAnIoError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this machine";
  const auto write_until_full = [] {
    PcapWriter writer("/dev/full");
    for (int i = 0; i < 100; ++i) writer.write_udp(kT0Ns, 2368, 2368, payload(1206, 0));
    writer.close();
  };
  EXPECT_THROW(write_until_full(), IoError);
}

}  // namespace
}  // namespace terrascope
