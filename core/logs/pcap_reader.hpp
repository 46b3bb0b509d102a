#pragma once
// Reads the UDP/IPv4 datagrams of a packet capture (pcap or pcapng, through libpcap): what a
// Velodyne sent, with the time each was captured. Link types: Ethernet (with 802.1Q tags),
// raw IPv4 and Linux cooked (SLL, SLL2).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/base/error.hpp"
#include "core/sensors/velodyne_packet.hpp"

struct pcap;  // libpcap's pcap_t, kept out of this header

namespace terrascope {

struct UdpDatagram {
  std::size_t frame = 0;        // 1-based frame number in the capture, as Wireshark counts
  std::int64_t capture_ns = 0;  // capture time, ns since the Unix epoch
  std::uint32_t src_ip = 0;     // IPv4 addresses, host byte order
  std::uint32_t dst_ip = 0;
  std::uint16_t src_port = 0;
  std::uint16_t dst_port = 0;
  std::span<const std::byte> payload;  // valid until the next call to PcapReader::next()
};

struct PcapReaderConfig {
  // Only datagrams sent to these ports are returned (others are counted warnings); empty
  // takes every port.
  std::vector<std::uint16_t> ports = {velodyne::kDataPort, velodyne::kPositionPort};
};

class PcapReader {
 public:
  // Throws IoError naming the file when it cannot be opened or is not a capture, ParseError
  // when its link type is not one we read.
  explicit PcapReader(const std::filesystem::path& path, PcapReaderConfig config = {});
  // The same on a capture held in memory (tests, fuzzing); `name` names it in messages.
  static PcapReader from_memory(std::vector<std::byte> bytes, std::string name, PcapReaderConfig config = {});

  PcapReader(PcapReader&&) noexcept;
  PcapReader& operator=(PcapReader&&) noexcept;
  ~PcapReader();

  // The next UDP datagram for our ports; nothing at the end of the capture. Frames that are
  // not UDP/IPv4, IP fragments, frames cut short by the snap length and other ports are
  // skipped as counted warnings; a file cut mid-record ends the capture with a warning.
  std::optional<UdpDatagram> next();

  const std::string& name() const { return name_; }
  std::size_t frames_read() const { return frames_; }
  const Diagnostics& diagnostics() const { return diagnostics_; }

 private:
  struct PcapCloser {
    void operator()(pcap* p) const;
  };

  PcapReader(std::string name, PcapReaderConfig config);
  void check_link_type();
  std::string frame_name() const;
  std::optional<UdpDatagram> parse_frame(std::span<const std::byte> frame, std::int64_t capture_ns);
  std::optional<UdpDatagram> parse_ipv4(std::span<const std::byte> ip, std::int64_t capture_ns);

  std::string name_;
  PcapReaderConfig config_;
  std::vector<std::byte> memory_;  // the capture bytes behind from_memory()'s FILE
  std::unique_ptr<pcap, PcapCloser> pcap_;
  int link_type_ = 0;
  std::size_t frames_ = 0;
  bool ended_ = false;
  Diagnostics diagnostics_;
};

}  // namespace terrascope
