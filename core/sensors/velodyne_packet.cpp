#include "core/sensors/velodyne_packet.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

namespace terrascope {
namespace {

using namespace velodyne;

std::uint8_t byte_at(std::span<const std::byte> b, std::size_t offset) {
  return std::to_integer<std::uint8_t>(b[offset]);
}

std::uint16_t read_u16le(std::span<const std::byte> b, std::size_t offset) {
  return static_cast<std::uint16_t>(byte_at(b, offset) | (byte_at(b, offset + 1) << 8));
}

std::uint32_t read_u32le(std::span<const std::byte> b, std::size_t offset) {
  return std::uint32_t{read_u16le(b, offset)} | (std::uint32_t{read_u16le(b, offset + 2)} << 16);
}

void write_u16le(std::span<std::byte> b, std::size_t offset, std::uint16_t v) {
  b[offset] = static_cast<std::byte>(v & 0xFF);
  b[offset + 1] = static_cast<std::byte>(v >> 8);
}

void write_u32le(std::span<std::byte> b, std::size_t offset, std::uint32_t v) {
  write_u16le(b, offset, static_cast<std::uint16_t>(v & 0xFFFF));
  write_u16le(b, offset + 2, static_cast<std::uint16_t>(v >> 16));
}

std::string hex(unsigned v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*X", digits, v);
  return buf;
}

std::size_t block_offset(int block) { return static_cast<std::size_t>(block) * kBlockBytes; }

// Reads block `b`; the reason when its flag or azimuth is wrong.
std::optional<std::string> read_block(std::span<const std::byte> p, int b, DataBlock& out) {
  const std::size_t at = block_offset(b);
  const std::uint16_t flag = read_u16le(p, at);
  if (flag != kBlockFlag) {
    return "block " + std::to_string(b) + " flag " + hex(flag, 4) + " at offset " + std::to_string(at) +
           " is not 0xEEFF";
  }
  out.azimuth_cdeg = read_u16le(p, at + 2);
  if (out.azimuth_cdeg >= kAzimuthUnitsPerTurn) {
    return "block " + std::to_string(b) + " azimuth " + std::to_string(out.azimuth_cdeg) + " at offset " +
           std::to_string(at + 2) + " is not below 36000 (0.01 deg)";
  }
  for (std::size_t c = 0; c < out.channels.size(); ++c) {
    const std::size_t ch = at + 4 + c * kChannelBytes;
    out.channels[c] = {read_u16le(p, ch), byte_at(p, ch + 2)};
  }
  return std::nullopt;
}

// Reads the return mode and product id; the reason when they are not ones we know.
std::optional<std::string> read_factory_bytes(std::span<const std::byte> p, DecodedPacket& out) {
  const std::uint8_t mode = byte_at(p, kReturnModeOffset);
  const std::uint8_t product = byte_at(p, kProductIdOffset);
  if (mode == 0 && product == 0) return std::nullopt;  // unset by older firmware: single return
  if (mode < static_cast<std::uint8_t>(ReturnMode::kStrongest) || mode > static_cast<std::uint8_t>(ReturnMode::kDual)) {
    return "return mode byte " + hex(mode, 2) + " at offset 1204 is not 0x37, 0x38 or 0x39";
  }
  out.return_mode = static_cast<ReturnMode>(mode);
  if (product == kProductIdHdl32e) {
    out.model = VelodyneModel::kHdl32e;
  } else if (product == kProductIdVlp16) {
    out.model = VelodyneModel::kVlp16;
  } else {
    return "product id byte " + hex(product, 2) + " at offset 1205 is not HDL-32E (0x21) or VLP-16 (0x22)";
  }
  return std::nullopt;
}

std::optional<std::string> read_data_packet(std::span<const std::byte> p, DecodedPacket& out) {
  if (p.size() != kDataPacketBytes) {
    return "data packet is " + std::to_string(p.size()) + " bytes, not 1206";
  }
  for (int b = 0; b < kBlocksPerPacket; ++b) {
    if (auto reason = read_block(p, b, out.blocks[static_cast<std::size_t>(b)])) return reason;
  }
  out.timestamp_us = read_u32le(p, kTimestampOffset);
  if (out.timestamp_us >= kMicrosecondsPerHour) {
    return "timestamp " + std::to_string(out.timestamp_us) + " us at offset 1200 is not within the hour";
  }
  return read_factory_bytes(p, out);
}

void check_timestamp(std::uint32_t timestamp_us, const char* what) {
  if (timestamp_us >= kMicrosecondsPerHour) {
    throw ConfigError(std::string(what) + ": timestamp " + std::to_string(timestamp_us) + " us is not within the hour");
  }
}

std::uint8_t product_id(VelodyneModel model) {
  return model == VelodyneModel::kVlp16 ? kProductIdVlp16 : kProductIdHdl32e;
}

}  // namespace

std::string_view to_string(ReturnMode mode) {
  switch (mode) {
    case ReturnMode::kStrongest:
      return "strongest";
    case ReturnMode::kLast:
      return "last";
    case ReturnMode::kDual:
      return "dual";
  }
  return "unknown";
}

std::string_view to_string(VelodyneModel model) {
  switch (model) {
    case VelodyneModel::kHdl32e:
      return "HDL-32E";
    case VelodyneModel::kVlp16:
      return "VLP-16";
  }
  return "unknown";
}

std::optional<DecodedPacket> decode_data_packet(std::span<const std::byte> payload, Diagnostics& diag,
                                                std::string_view where) {
  DecodedPacket out;
  if (const auto reason = read_data_packet(payload, out)) {
    diag.warn(WarningKind::kBadRecord, std::string(where) + ": " + *reason);
    return std::nullopt;
  }
  return out;
}

std::array<std::byte, kDataPacketBytes> encode_data_packet(const std::array<DataBlock, kBlocksPerPacket>& blocks,
                                                           std::uint32_t timestamp_us, ReturnMode mode,
                                                           VelodyneModel model) {
  check_timestamp(timestamp_us, "encode_data_packet");
  std::array<std::byte, kDataPacketBytes> out{};
  for (int b = 0; b < kBlocksPerPacket; ++b) {
    const DataBlock& block = blocks[static_cast<std::size_t>(b)];
    if (block.azimuth_cdeg >= kAzimuthUnitsPerTurn) {
      throw ConfigError("encode_data_packet: block " + std::to_string(b) + " azimuth " +
                        std::to_string(block.azimuth_cdeg) + " is not below 36000 (0.01 deg)");
    }
    const std::size_t at = block_offset(b);
    write_u16le(out, at, kBlockFlag);
    write_u16le(out, at + 2, block.azimuth_cdeg);
    for (std::size_t c = 0; c < block.channels.size(); ++c) {
      const std::size_t ch = at + 4 + c * kChannelBytes;
      write_u16le(out, ch, block.channels[c].distance_2mm);
      out[ch + 2] = static_cast<std::byte>(block.channels[c].intensity);
    }
  }
  write_u32le(out, kTimestampOffset, timestamp_us);
  out[kReturnModeOffset] = static_cast<std::byte>(mode);
  out[kProductIdOffset] = static_cast<std::byte>(product_id(model));
  return out;
}

std::array<std::byte, kDataPacketBytes> encode_hdl32e_packet(const std::array<Hdl32eFiring, kBlocksPerPacket>& firings,
                                                             std::uint32_t timestamp_us, ReturnMode mode) {
  return encode_data_packet(firings, timestamp_us, mode, VelodyneModel::kHdl32e);
}

std::optional<PositionPacket> decode_position_packet(std::span<const std::byte> payload, Diagnostics& diag,
                                                     std::string_view where) {
  const std::string at(where);
  if (payload.size() != kPositionPacketBytes) {
    diag.warn(WarningKind::kBadRecord,
              at + ": position packet is " + std::to_string(payload.size()) + " bytes, not 512");
    return std::nullopt;
  }
  PositionPacket out;
  out.timestamp_us = read_u32le(payload, kPositionTimestampOffset);
  if (out.timestamp_us >= kMicrosecondsPerHour) {
    diag.warn(WarningKind::kBadRecord, at + ": position packet timestamp " + std::to_string(out.timestamp_us) +
                                           " us at offset 198 is not within the hour");
    return std::nullopt;
  }
  const std::uint8_t pps = byte_at(payload, kPpsStatusOffset);
  if (pps > static_cast<std::uint8_t>(PpsStatus::kError)) {
    diag.warn(WarningKind::kBadRecord, at + ": PPS status byte " + hex(pps, 2) + " at offset 202 is not 0..3");
    return std::nullopt;
  }
  out.pps = static_cast<PpsStatus>(pps);
  const auto text = payload.subspan(kNmeaOffset);
  const auto end = std::find(text.begin(), text.end(), std::byte{0});
  const std::string_view sentence(reinterpret_cast<const char*>(text.data()),
                                  static_cast<std::size_t>(end - text.begin()));
  if (!sentence.empty()) out.fix = parse_gprmc(sentence, diag, at + " offset 206");
  return out;
}

std::array<std::byte, kPositionPacketBytes> encode_position_packet(const RmcFix& fix, std::uint32_t timestamp_us,
                                                                   PpsStatus pps) {
  check_timestamp(timestamp_us, "encode_position_packet");
  const std::string sentence = format_gprmc(fix);
  std::array<std::byte, kPositionPacketBytes> out{};
  if (sentence.size() > out.size() - kNmeaOffset) {
    throw ConfigError("encode_position_packet: sentence of " + std::to_string(sentence.size()) + " bytes does not fit");
  }
  write_u32le(out, kPositionTimestampOffset, timestamp_us);
  out[kPpsStatusOffset] = static_cast<std::byte>(pps);
  std::transform(sentence.begin(), sentence.end(), out.begin() + static_cast<std::ptrdiff_t>(kNmeaOffset),
                 [](char c) { return static_cast<std::byte>(c); });
  return out;
}

}  // namespace terrascope
