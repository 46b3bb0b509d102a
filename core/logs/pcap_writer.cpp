#include "core/logs/pcap_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>
#include <vector>

#include <pcap/pcap.h>

#include "core/base/error.hpp"

namespace terrascope {
namespace {

constexpr std::size_t kEthernetBytes = 14;
constexpr std::size_t kIpv4Bytes = 20;
constexpr std::size_t kUdpBytes = 8;
constexpr int kSnapLen = 262'144;  // libpcap's largest snap length
constexpr std::uint8_t kTtl = 64;
constexpr std::uint8_t kProtocolUdp = 17;
constexpr std::int64_t kMaxSeconds = std::int64_t{1} << 32;  // pcap stores seconds as uint32

void put_u16be(std::vector<std::byte>& b, std::size_t at, std::uint32_t v) {
  b[at] = static_cast<std::byte>((v >> 8) & 0xFF);
  b[at + 1] = static_cast<std::byte>(v & 0xFF);
}

template <std::size_t N>
void put_bytes(std::vector<std::byte>& b, std::size_t at, const std::array<std::uint8_t, N>& v) {
  for (std::size_t i = 0; i < N; ++i) b[at + i] = static_cast<std::byte>(v[i]);
}

// RFC 1071 one's-complement sum of big-endian 16-bit words (odd byte padded with 0), unfolded.
std::uint32_t ones_sum(std::span<const std::byte> b, std::uint32_t sum = 0) {
  for (std::size_t i = 0; i + 1 < b.size(); i += 2) {
    sum += (std::to_integer<std::uint32_t>(b[i]) << 8) | std::to_integer<std::uint32_t>(b[i + 1]);
  }
  if (b.size() % 2 == 1) sum += std::to_integer<std::uint32_t>(b.back()) << 8;
  return sum;
}

std::uint16_t fold_complement(std::uint32_t sum) {
  while ((sum >> 16) != 0) sum = (sum & 0xFFFF) + (sum >> 16);
  return static_cast<std::uint16_t>(~sum & 0xFFFF);
}

// Ethernet II + IPv4 (header checksum) + UDP (checksum over the pseudo-header) around `payload`.
std::vector<std::byte> udp_frame(const PcapWriterConfig& c, std::uint16_t ip_id, std::uint16_t src_port,
                                 std::uint16_t dst_port, std::span<const std::byte> payload) {
  const std::size_t udp_len = kUdpBytes + payload.size();
  const std::size_t ip_len = kIpv4Bytes + udp_len;
  std::vector<std::byte> f(kEthernetBytes + ip_len);
  put_bytes(f, 0, c.dst_mac);
  put_bytes(f, 6, c.src_mac);
  put_u16be(f, 12, 0x0800);
  const std::size_t ip = kEthernetBytes;
  f[ip] = std::byte{0x45};  // version 4, 5 words of header
  put_u16be(f, ip + 2, static_cast<std::uint32_t>(ip_len));
  put_u16be(f, ip + 4, ip_id);
  put_u16be(f, ip + 6, 0x4000);  // don't fragment
  f[ip + 8] = std::byte{kTtl};
  f[ip + 9] = std::byte{kProtocolUdp};
  put_bytes(f, ip + 12, c.src_ip);
  put_bytes(f, ip + 16, c.dst_ip);
  put_u16be(f, ip + 10, fold_complement(ones_sum(std::span(f).subspan(ip, kIpv4Bytes))));

  const std::size_t udp = ip + kIpv4Bytes;
  put_u16be(f, udp, src_port);
  put_u16be(f, udp + 2, dst_port);
  put_u16be(f, udp + 4, static_cast<std::uint32_t>(udp_len));
  std::copy(payload.begin(), payload.end(), f.begin() + static_cast<std::ptrdiff_t>(udp + kUdpBytes));
  // Pseudo-header: source and destination address, protocol, UDP length.
  std::uint32_t sum = ones_sum(std::span(f).subspan(ip + 12, 8)) + kProtocolUdp + static_cast<std::uint32_t>(udp_len);
  std::uint16_t check = fold_complement(ones_sum(std::span(f).subspan(udp, udp_len), sum));
  put_u16be(f, udp + 6, check == 0 ? 0xFFFF : check);  // 0 would mean "no checksum"
  return f;
}

}  // namespace

void PcapWriter::PcapCloser::operator()(pcap* p) const { pcap_close(p); }
void PcapWriter::DumperCloser::operator()(pcap_dumper* d) const { pcap_dump_close(d); }

PcapWriter::PcapWriter(const std::filesystem::path& path, PcapWriterConfig config)
    : name_(path.string()), config_(config) {
  pcap_.reset(pcap_open_dead_with_tstamp_precision(
      DLT_EN10MB, kSnapLen, config_.nanosecond_timestamps ? PCAP_TSTAMP_PRECISION_NANO : PCAP_TSTAMP_PRECISION_MICRO));
  if (!pcap_) throw IoError(name_ + ": cannot set up a pcap writer");
  dumper_.reset(pcap_dump_open(pcap_.get(), path.c_str()));
  if (!dumper_) throw IoError(name_ + ": cannot create: " + pcap_geterr(pcap_.get()));
}

PcapWriter::PcapWriter(PcapWriter&&) noexcept = default;
PcapWriter& PcapWriter::operator=(PcapWriter&&) noexcept = default;
PcapWriter::~PcapWriter() = default;

void PcapWriter::write_udp(std::int64_t capture_ns, std::uint16_t src_port, std::uint16_t dst_port,
                           std::span<const std::byte> payload) {
  if (!dumper_) throw IoError(name_ + ": write after close");
  if (capture_ns < 0 || capture_ns / 1'000'000'000 >= kMaxSeconds) {
    throw ConfigError(name_ + ": capture time " + std::to_string(capture_ns) + " ns does not fit a pcap timestamp");
  }
  if (payload.size() > kMaxPayloadBytes) {
    throw ConfigError(name_ + ": UDP payload of " + std::to_string(payload.size()) + " bytes is over 65507");
  }
  const std::vector<std::byte> frame = udp_frame(config_, ip_id_++, src_port, dst_port, payload);
  pcap_pkthdr header{};
  header.ts.tv_sec = static_cast<time_t>(capture_ns / 1'000'000'000);
  const std::int64_t sub_second_ns = capture_ns % 1'000'000'000;
  header.ts.tv_usec = static_cast<suseconds_t>(config_.nanosecond_timestamps ? sub_second_ns : sub_second_ns / 1000);
  header.caplen = static_cast<bpf_u_int32>(frame.size());
  header.len = header.caplen;
  pcap_dump(reinterpret_cast<u_char*>(dumper_.get()), &header, reinterpret_cast<const u_char*>(frame.data()));
  check_stream("cannot write");
  ++written_;
}

void PcapWriter::close() {
  if (!dumper_) return;
  const bool flushed = pcap_dump_flush(dumper_.get()) == 0;
  const int error = errno;
  dumper_.reset();  // closes the file whatever happened
  if (!flushed) throw IoError(name_ + ": cannot write: " + std::strerror(error));
}

void PcapWriter::check_stream(const char* what) const {
  if (std::ferror(pcap_dump_file(dumper_.get())) != 0) {
    throw IoError(name_ + ": " + what + ": " + std::strerror(errno));
  }
}

}  // namespace terrascope
