#pragma once
// The UDP payloads a Velodyne HDL-32E or VLP-16 sends (HDL-32E and VLP-16 user manuals):
// data packets (1206 bytes, port 2368) and position packets (512 bytes, port 8308, NMEA
// $GPRMC at byte 206). Decoding bounds-checks every field; encoding is what the simulator
// sends and what the tests feed the decoder.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "core/base/error.hpp"
#include "core/sensors/nmea.hpp"

namespace terrascope {

namespace velodyne {

inline constexpr std::uint16_t kDataPort = 2368;
inline constexpr std::uint16_t kPositionPort = 8308;

// Data packet: 12 blocks of (flag, azimuth, 32 channels), then timestamp and factory bytes.
inline constexpr std::size_t kDataPacketBytes = 1206;
inline constexpr int kBlocksPerPacket = 12;
inline constexpr int kChannelsPerBlock = 32;
inline constexpr std::size_t kBlockBytes = 100;  // 2 flag + 2 azimuth + 32 × 3
inline constexpr std::size_t kChannelBytes = 3;  // uint16 distance + uint8 intensity
inline constexpr std::size_t kTimestampOffset = 1200;
inline constexpr std::size_t kReturnModeOffset = 1204;
inline constexpr std::size_t kProductIdOffset = 1205;
inline constexpr std::uint16_t kBlockFlag = 0xEEFF;           // bytes FF EE
inline constexpr std::uint16_t kAzimuthUnitsPerTurn = 36000;  // azimuth in 0.01°
inline constexpr double kDistanceUnit_m = 0.002;
inline constexpr std::uint32_t kMicrosecondsPerHour = 3'600'000'000U;
inline constexpr std::uint8_t kProductIdHdl32e = 0x21;
inline constexpr std::uint8_t kProductIdVlp16 = 0x22;

// Position packet.
inline constexpr std::size_t kPositionPacketBytes = 512;
inline constexpr std::size_t kPositionTimestampOffset = 198;
inline constexpr std::size_t kPpsStatusOffset = 202;
inline constexpr std::size_t kNmeaOffset = 206;

}  // namespace velodyne

enum class ReturnMode : std::uint8_t { kStrongest = 0x37, kLast = 0x38, kDual = 0x39 };
enum class VelodyneModel : std::uint8_t { kHdl32e, kVlp16 };
enum class PpsStatus : std::uint8_t { kAbsent = 0, kSynchronizing = 1, kLocked = 2, kError = 3 };

std::string_view to_string(ReturnMode mode);
std::string_view to_string(VelodyneModel model);

// One channel of a block: distance 0 means no return.
struct ChannelReturn {
  std::uint16_t distance_2mm = 0;
  std::uint8_t intensity = 0;  // calibrated reflectivity, 0..255
};

// One data block. HDL-32E: one firing of lasers 0–31. VLP-16: two firing sequences of lasers
// 0–15 (channels 0–15, then 16–31), the second half a block period later.
struct DataBlock {
  std::uint16_t azimuth_cdeg = 0;  // 0.01°, clockwise seen from above, 0 = forward; 0..35999
  std::array<ChannelReturn, velodyne::kChannelsPerBlock> channels{};
};
using Hdl32eFiring = DataBlock;

struct DecodedPacket {
  std::array<DataBlock, velodyne::kBlocksPerPacket> blocks{};
  std::uint32_t timestamp_us = 0;  // µs past the top of the hour of the packet's first firing
  ReturnMode return_mode = ReturnMode::kStrongest;
  // From the product id byte; nothing when both factory bytes are 0, as some older firmware
  // sends them (the decoder then uses its configured model and takes the mode as strongest).
  std::optional<VelodyneModel> model;
};

// Validates length (1206), every block flag (0xEEFF), azimuths (< 36000), the timestamp
// (< 1 h) and the factory bytes. Nothing, with one counted kBadRecord warning naming `where`
// and the offending field and byte offset, when any is wrong.
std::optional<DecodedPacket> decode_data_packet(std::span<const std::byte> payload, Diagnostics& diag,
                                                std::string_view where);

// The 1206-byte payload of `blocks`. Throws ConfigError when an azimuth is ≥ 36000 or the
// timestamp is ≥ 1 h.
std::array<std::byte, velodyne::kDataPacketBytes> encode_data_packet(
    const std::array<DataBlock, velodyne::kBlocksPerPacket>& blocks, std::uint32_t timestamp_us, ReturnMode mode,
    VelodyneModel model);
std::array<std::byte, velodyne::kDataPacketBytes> encode_hdl32e_packet(
    const std::array<Hdl32eFiring, velodyne::kBlocksPerPacket>& firings, std::uint32_t timestamp_us, ReturnMode mode);

struct PositionPacket {
  std::uint32_t timestamp_us = 0;  // µs past the top of the hour when the packet was assembled
  PpsStatus pps = PpsStatus::kAbsent;
  std::optional<RmcFix> fix;  // nothing when the packet carries no sentence or a bad one
};

// Validates length (512), timestamp and PPS byte (nothing and a kBadRecord warning otherwise).
// An all-zero sentence area (no GPS attached) is no fix and no warning; a sentence that does
// not parse is no fix and a warning (see parse_gprmc), the packet is still returned.
std::optional<PositionPacket> decode_position_packet(std::span<const std::byte> payload, Diagnostics& diag,
                                                     std::string_view where);

// The 512-byte payload carrying format_gprmc(fix). Throws ConfigError when the timestamp is
// ≥ 1 h or the fix cannot be formatted.
std::array<std::byte, velodyne::kPositionPacketBytes> encode_position_packet(const RmcFix& fix,
                                                                             std::uint32_t timestamp_us,
                                                                             PpsStatus pps = PpsStatus::kLocked);

}  // namespace terrascope
