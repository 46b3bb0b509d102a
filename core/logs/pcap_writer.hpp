#pragma once
// Writes UDP datagrams as a standard pcap capture (Ethernet + IPv4 + UDP, through libpcap), the
// file tcpdump, Wireshark and VeloView read: what the simulator and live recording produce.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

struct pcap;
struct pcap_dumper;

namespace terrascope {

struct PcapWriterConfig {
  std::array<std::uint8_t, 4> src_ip = {192, 168, 1, 201};  // a Velodyne's factory address
  std::array<std::uint8_t, 4> dst_ip = {255, 255, 255, 255};
  std::array<std::uint8_t, 6> src_mac = {0x60, 0x76, 0x88, 0x00, 0x00, 0x01};  // Velodyne's OUI
  std::array<std::uint8_t, 6> dst_mac = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  // Microsecond timestamps (the classic format every tool reads) unless set; capture times
  // are then truncated to the microsecond.
  bool nanosecond_timestamps = false;
};

class PcapWriter {
 public:
  static constexpr std::size_t kMaxPayloadBytes = 65'507;  // 65535 − IPv4 header − UDP header

  // Throws IoError naming the file when it cannot be created.
  explicit PcapWriter(const std::filesystem::path& path, PcapWriterConfig config = {});
  PcapWriter(PcapWriter&&) noexcept;
  PcapWriter& operator=(PcapWriter&&) noexcept;
  // Closes the file if close() was not called; an error at that point is lost.
  ~PcapWriter();

  // Appends one datagram captured at `capture_ns` (0 ≤ t < 2^32 s). Throws ConfigError for a
  // time or payload size a pcap cannot hold, IoError when the file cannot be written.
  void write_udp(std::int64_t capture_ns, std::uint16_t src_port, std::uint16_t dst_port,
                 std::span<const std::byte> payload);

  // Flushes and closes; throws IoError when the data did not reach the file (disk full).
  void close();

  std::size_t datagrams_written() const { return written_; }

 private:
  struct PcapCloser {
    void operator()(pcap* p) const;
  };
  struct DumperCloser {
    void operator()(pcap_dumper* d) const;
  };

  void check_stream(const char* what) const;

  std::string name_;
  PcapWriterConfig config_;
  std::unique_ptr<pcap, PcapCloser> pcap_;
  std::unique_ptr<pcap_dumper, DumperCloser> dumper_;
  std::uint16_t ip_id_ = 0;
  std::size_t written_ = 0;
};

}  // namespace terrascope
