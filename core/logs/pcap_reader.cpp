#include "core/logs/pcap_reader.hpp"

#include <algorithm>
#include <cstdio>
#include <utility>

#include <pcap/pcap.h>

namespace terrascope {
namespace {

constexpr std::uint16_t kEtherTypeIpv4 = 0x0800;
constexpr std::uint16_t kEtherTypeVlan = 0x8100;
constexpr std::uint16_t kEtherTypeQinQ = 0x88A8;
constexpr std::size_t kEthernetHeaderBytes = 14;
constexpr std::size_t kVlanTagBytes = 4;
constexpr std::size_t kSllHeaderBytes = 16;
constexpr std::size_t kSll2HeaderBytes = 20;
constexpr std::size_t kIpv4MinHeaderBytes = 20;
constexpr std::size_t kUdpHeaderBytes = 8;
constexpr std::uint8_t kIpProtocolUdp = 17;
constexpr std::uint16_t kIpMoreFragments = 0x2000;
constexpr std::uint16_t kIpFragmentOffsetMask = 0x1FFF;
constexpr std::int64_t kMaxCaptureSeconds = 9'000'000'000;  // keeps capture_ns within int64

std::uint8_t u8(std::span<const std::byte> b, std::size_t at) { return std::to_integer<std::uint8_t>(b[at]); }

std::uint16_t u16be(std::span<const std::byte> b, std::size_t at) {
  return static_cast<std::uint16_t>((u8(b, at) << 8) | u8(b, at + 1));
}

std::uint32_t u32be(std::span<const std::byte> b, std::size_t at) {
  return (std::uint32_t{u16be(b, at)} << 16) | u16be(b, at + 2);
}

std::string hex4(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%04X", v);
  return buf;
}

bool supported_link_type(int dlt) {
  return dlt == DLT_EN10MB || dlt == DLT_RAW || dlt == DLT_IPV4 || dlt == DLT_LINUX_SLL || dlt == DLT_LINUX_SLL2;
}

std::string ports_text(const std::vector<std::uint16_t>& ports) {
  std::string s;
  for (const auto p : ports) s += (s.empty() ? "" : ", ") + std::to_string(p);
  return s;
}

}  // namespace

void PcapReader::PcapCloser::operator()(pcap* p) const { pcap_close(p); }

PcapReader::PcapReader(std::string name, PcapReaderConfig config)
    : name_(std::move(name)), config_(std::move(config)) {}

PcapReader::PcapReader(const std::filesystem::path& path, PcapReaderConfig config)
    : PcapReader(path.string(), std::move(config)) {
  char errbuf[PCAP_ERRBUF_SIZE] = {};
  pcap_.reset(pcap_open_offline_with_tstamp_precision(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, errbuf));
  if (!pcap_) throw IoError(name_ + ": cannot read as a packet capture: " + errbuf);
  check_link_type();
}

PcapReader PcapReader::from_memory(std::vector<std::byte> bytes, std::string name, PcapReaderConfig config) {
  PcapReader reader(std::move(name), std::move(config));
  reader.memory_ = std::move(bytes);
  if (reader.memory_.empty()) throw IoError(reader.name_ + ": cannot read as a packet capture: empty");
  FILE* file = fmemopen(reader.memory_.data(), reader.memory_.size(), "rb");
  if (file == nullptr) throw IoError(reader.name_ + ": cannot open the capture in memory");
  char errbuf[PCAP_ERRBUF_SIZE] = {};
  reader.pcap_.reset(pcap_fopen_offline_with_tstamp_precision(file, PCAP_TSTAMP_PRECISION_NANO, errbuf));
  if (!reader.pcap_) {
    std::fclose(file);  // libpcap closes the FILE only once it has opened it
    throw IoError(reader.name_ + ": cannot read as a packet capture: " + errbuf);
  }
  reader.check_link_type();
  return reader;
}

PcapReader::PcapReader(PcapReader&&) noexcept = default;
PcapReader& PcapReader::operator=(PcapReader&&) noexcept = default;
PcapReader::~PcapReader() = default;

void PcapReader::check_link_type() {
  link_type_ = pcap_datalink(pcap_.get());
  if (!supported_link_type(link_type_)) {
    const char* dlt_name = pcap_datalink_val_to_name(link_type_);
    throw ParseError(name_ + ": link type " + std::to_string(link_type_) + " (" + (dlt_name ? dlt_name : "unknown") +
                     ") is not Ethernet, raw IPv4 or Linux cooked");
  }
}

std::string PcapReader::frame_name() const { return name_ + " frame " + std::to_string(frames_); }

std::optional<UdpDatagram> PcapReader::next() {
  while (!ended_) {
    pcap_pkthdr* header = nullptr;
    const u_char* data = nullptr;
    const int rc = pcap_next_ex(pcap_.get(), &header, &data);
    if (rc == 0) continue;  // only live captures time out
    if (rc == PCAP_ERROR_BREAK) break;
    if (rc != 1) {
      diagnostics_.warn(WarningKind::kTruncated, name_ + " after frame " + std::to_string(frames_) + ": " +
                                                     pcap_geterr(pcap_.get()) + "; the rest of the file is ignored");
      break;
    }
    ++frames_;
    const std::string where = frame_name();
    if (header->caplen < header->len) {
      diagnostics_.warn(WarningKind::kTruncated, where + ": only " + std::to_string(header->caplen) + " of " +
                                                     std::to_string(header->len) + " bytes captured");
      continue;
    }
    const std::int64_t seconds = header->ts.tv_sec;
    if (seconds < 0 || seconds > kMaxCaptureSeconds) {
      diagnostics_.warn(WarningKind::kBadRecord,
                        where + ": capture time " + std::to_string(seconds) + " s is out of range");
      continue;
    }
    // Opened with nanosecond precision: tv_usec holds nanoseconds.
    const std::int64_t capture_ns = seconds * 1'000'000'000 + header->ts.tv_usec;
    const std::span<const std::byte> frame(reinterpret_cast<const std::byte*>(data), header->caplen);
    if (auto datagram = parse_frame(frame, capture_ns)) return datagram;
  }
  ended_ = true;
  return std::nullopt;
}

std::optional<UdpDatagram> PcapReader::parse_frame(std::span<const std::byte> frame, std::int64_t capture_ns) {
  const std::string where = frame_name();
  std::size_t at = 0;
  std::optional<std::uint16_t> ether_type;
  if (link_type_ == DLT_EN10MB) {
    at = kEthernetHeaderBytes;
    if (frame.size() >= at) ether_type = u16be(frame, at - 2);
    while (ether_type && (*ether_type == kEtherTypeVlan || *ether_type == kEtherTypeQinQ)) {
      at += kVlanTagBytes;
      ether_type = frame.size() >= at ? std::optional(u16be(frame, at - 2)) : std::nullopt;
    }
  } else if (link_type_ == DLT_LINUX_SLL) {
    at = kSllHeaderBytes;
    if (frame.size() >= at) ether_type = u16be(frame, 14);
  } else if (link_type_ == DLT_LINUX_SLL2) {
    at = kSll2HeaderBytes;
    if (frame.size() >= at) ether_type = u16be(frame, 0);
  } else {
    ether_type = kEtherTypeIpv4;  // raw IP: the version nibble tells
  }
  if (!ether_type) {
    diagnostics_.warn(WarningKind::kTruncated,
                      where + ": " + std::to_string(frame.size()) + " bytes, too short for its link-layer header");
    return std::nullopt;
  }
  if (*ether_type != kEtherTypeIpv4) {
    diagnostics_.warn(WarningKind::kIgnoredPacket, where + ": not IPv4 (EtherType " + hex4(*ether_type) + ")");
    return std::nullopt;
  }
  return parse_ipv4(frame.subspan(at), capture_ns);
}

std::optional<UdpDatagram> PcapReader::parse_ipv4(std::span<const std::byte> ip, std::int64_t capture_ns) {
  const std::string where = frame_name();
  if (ip.size() < kIpv4MinHeaderBytes || (u8(ip, 0) >> 4) != 4) {
    diagnostics_.warn(WarningKind::kIgnoredPacket, where + ": not an IPv4 packet");
    return std::nullopt;
  }
  const std::size_t header_bytes = std::size_t{u8(ip, 0) & 0x0Fu} * 4;
  const std::size_t total_bytes = u16be(ip, 2);
  if (header_bytes < kIpv4MinHeaderBytes || total_bytes < header_bytes || total_bytes > ip.size()) {
    diagnostics_.warn(WarningKind::kTruncated, where + ": IPv4 header says " + std::to_string(total_bytes) +
                                                   " bytes (header " + std::to_string(header_bytes) +
                                                   "), frame holds " + std::to_string(ip.size()));
    return std::nullopt;
  }
  const std::uint16_t fragment = u16be(ip, 6);
  if ((fragment & kIpMoreFragments) != 0 || (fragment & kIpFragmentOffsetMask) != 0) {
    diagnostics_.warn(WarningKind::kIgnoredPacket, where + ": IPv4 fragment (fragments are not reassembled)");
    return std::nullopt;
  }
  if (u8(ip, 9) != kIpProtocolUdp) {
    diagnostics_.warn(WarningKind::kIgnoredPacket,
                      where + ": IP protocol " + std::to_string(u8(ip, 9)) + " is not UDP");
    return std::nullopt;
  }
  const auto udp = ip.subspan(header_bytes, total_bytes - header_bytes);
  const std::size_t udp_bytes = udp.size() >= kUdpHeaderBytes ? u16be(udp, 4) : 0;
  if (udp_bytes < kUdpHeaderBytes || udp_bytes > udp.size()) {
    diagnostics_.warn(WarningKind::kTruncated, where + ": UDP length " + std::to_string(udp_bytes) +
                                                   " does not fit the " + std::to_string(udp.size()) +
                                                   " bytes of IP payload");
    return std::nullopt;
  }
  UdpDatagram d{frames_,
                capture_ns,
                u32be(ip, 12),
                u32be(ip, 16),
                u16be(udp, 0),
                u16be(udp, 2),
                udp.subspan(kUdpHeaderBytes, udp_bytes - kUdpHeaderBytes)};
  const auto& ports = config_.ports;
  if (!ports.empty() && std::find(ports.begin(), ports.end(), d.dst_port) == ports.end()) {
    diagnostics_.warn(WarningKind::kIgnoredPacket,
                      where + ": UDP port " + std::to_string(d.dst_port) + " is not one of " + ports_text(ports));
    return std::nullopt;
  }
  return d;
}

}  // namespace terrascope
