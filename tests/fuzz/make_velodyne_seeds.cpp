// Writes the seed corpora of fuzz_velodyne_packet and fuzz_pcap with our own encoder and
// writer (no bytes from real captures): make_velodyne_seeds tests/fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include "core/sensors/nmea.hpp"
#include "core/logs/pcap_writer.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace {

namespace fs = std::filesystem;
using terrascope::DataBlock;
using terrascope::ReturnMode;
using terrascope::VelodyneModel;
using Bytes = std::vector<std::byte>;
using Blocks = std::array<DataBlock, terrascope::velodyne::kBlocksPerPacket>;

constexpr std::int64_t kT0Ns = 1'453'364'282'708'714'000;  // 2016-01-21 08:18:02.708714

void write(const fs::path& p, std::span<const std::byte> b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::vector<char> c((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Bytes b(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) b[i] = static_cast<std::byte>(c[i]);
  return b;
}

void append(Bytes& b, std::span<const std::byte> more) { b.insert(b.end(), more.begin(), more.end()); }

void put_u32le(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xFF));
}

// Block b at first + 20·b (0.01°), every few channels returning.
Blocks blocks(int first_cdeg, bool dual) {
  Blocks out{};
  for (std::size_t b = 0; b < out.size(); ++b) {
    const std::size_t firing = dual ? b / 2 : b;
    out[b].azimuth_cdeg = static_cast<std::uint16_t>((first_cdeg + 20 * static_cast<int>(firing)) % 36000);
    for (std::size_t c = 0; c < out[b].channels.size(); c += 3) {
      out[b].channels[c] = {static_cast<std::uint16_t>(1000 + 37 * c + (dual && b % 2 ? 5 : 0)),
                            static_cast<std::uint8_t>(c * 8)};
    }
  }
  return out;
}

terrascope::RmcFix fix() {
  terrascope::RmcFix f;
  f.utc_ns = kT0Ns;
  f.valid = true;
  f.lat_deg = 36.8;
  f.lon_deg = -2.4;
  f.speed_mps = 0.5;
  f.course_deg = 90.0;
  return f;
}

void packet_seeds(const fs::path& dir) {
  fs::create_directories(dir);
  write(dir / "hdl32e_strongest.bin",
        terrascope::encode_hdl32e_packet(blocks(100, false), 1000, ReturnMode::kStrongest));
  write(dir / "vlp16_dual.bin",
        terrascope::encode_data_packet(blocks(200, true), 2000, ReturnMode::kDual, VelodyneModel::kVlp16));
  Bytes wrap;  // two packets across the azimuth wrap
  append(wrap, terrascope::encode_hdl32e_packet(blocks(35800, false), 3000, ReturnMode::kStrongest));
  append(wrap, terrascope::encode_hdl32e_packet(blocks(40, false), 3553, ReturnMode::kStrongest));
  write(dir / "hdl32e_wrap.bin", wrap);
  auto bad = terrascope::encode_hdl32e_packet(blocks(0, false), 0, ReturnMode::kLast);
  bad[500] = std::byte{0};
  write(dir / "bad_flag.bin", bad);
  write(dir / "position.bin", terrascope::encode_position_packet(fix(), 1'082'708'714));
  const std::string s = terrascope::format_gprmc(fix());
  write(dir / "gprmc.txt", std::as_bytes(std::span(s.data(), s.size())));
}

void pcap_seeds(const fs::path& dir) {
  fs::create_directories(dir);
  const auto data = terrascope::encode_hdl32e_packet(blocks(35900, false), 1000, ReturnMode::kStrongest);
  const auto data2 = terrascope::encode_hdl32e_packet(blocks(140, false), 1553, ReturnMode::kStrongest);
  const auto position = terrascope::encode_position_packet(fix(), 1200);
  {
    terrascope::PcapWriter w(dir / "ethernet_us.pcap");
    w.write_udp(kT0Ns, 2368, 2368, data);
    w.write_udp(kT0Ns + 200'000, 8308, 8308, position);
    w.write_udp(kT0Ns + 553'000, 2368, 2368, data2);
    w.write_udp(kT0Ns + 600'000, 5000, 9999, std::span(position).first(20));
    w.close();
  }
  {
    terrascope::PcapWriter w(dir / "ethernet_ns.pcap", {.nanosecond_timestamps = true});
    w.write_udp(kT0Ns + 123, 2368, 2368, data);
    w.close();
  }
  const Bytes full = read(dir / "ethernet_us.pcap");
  write(dir / "cut_mid_record.pcap", std::span(full).first(full.size() - 700));

  // A Linux cooked (SLL2) capture of one datagram: the IPv4 packet behind a 20-byte header.
  const Bytes ns = read(dir / "ethernet_ns.pcap");
  const auto ip = std::span(ns).subspan(24 + 16 + 14);
  Bytes sll2;
  for (const std::uint32_t v : {0xA1B2C3D4U, 2U | 4U << 16, 0U, 0U, 65535U, 276U}) put_u32le(sll2, v);
  for (const std::uint32_t v : {1'453'364'282U, 708'714U, static_cast<std::uint32_t>(ip.size() + 20),
                                static_cast<std::uint32_t>(ip.size() + 20)}) {
    put_u32le(sll2, v);
  }
  sll2.push_back(std::byte{0x08});
  sll2.resize(sll2.size() + 19);
  append(sll2, ip);
  write(dir / "linux_sll2.pcap", sll2);

  // The same datagram as pcapng: section header, interface description, enhanced packet.
  Bytes ng;
  for (const std::uint32_t v : {0x0A0D0D0AU, 28U, 0x1A2B3C4DU, 1U, 0xFFFFFFFFU, 0xFFFFFFFFU, 28U}) put_u32le(ng, v);
  for (const std::uint32_t v : {1U, 20U, 1U, 65535U, 20U}) put_u32le(ng, v);
  const auto frame = std::span(ns).subspan(24 + 16);
  const std::size_t padded = (frame.size() + 3) / 4 * 4;
  const auto epb_len = static_cast<std::uint32_t>(32 + padded);
  const auto len = static_cast<std::uint32_t>(frame.size());
  for (const std::uint32_t v : {6U, epb_len, 0U, 0x00052A0BU, 0x8B5C1D00U, len, len}) put_u32le(ng, v);
  append(ng, frame);
  ng.resize(ng.size() + padded - frame.size());
  put_u32le(ng, epb_len);
  write(dir / "ethernet.pcapng", ng);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_ROOT\n", argv[0]);
    return 2;
  }
  packet_seeds(fs::path(argv[1]) / "velodyne_packet");
  pcap_seeds(fs::path(argv[1]) / "pcap");
  return 0;
}
