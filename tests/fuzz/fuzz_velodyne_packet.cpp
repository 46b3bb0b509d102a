// Fuzz target: arbitrary bytes as a Velodyne data packet, a position packet and an NMEA
// sentence, then cut into 1206-byte packets fed to a VelodyneDecoder whose sweeps must stay
// well-formed (spans in order, inside the points, times increasing, finite coordinates).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>

#include "core/sensors/nmea.hpp"
#include "core/sensors/velodyne_decoder.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace {

void check_sweep(const terrascope::LidarSweep& sweep) {
  std::uint32_t next = 0;
  std::int64_t last_ns = sweep.stamp_ns - 1;
  for (const auto& f : sweep.firings) {
    if (f.begin < next || f.end <= f.begin || f.end > sweep.points.size()) std::abort();
    if (f.stamp_ns <= last_ns) std::abort();  // firing times strictly increase
    next = f.end;
    last_ns = f.stamp_ns;
  }
  for (const auto& p : sweep.points) {
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.z_m)) std::abort();
    if (p.intensity < 0.0F || p.intensity > 1.0F) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span(data, size));
  terrascope::Diagnostics diag;
  (void)terrascope::decode_data_packet(bytes, diag, "fuzz");
  (void)terrascope::decode_position_packet(bytes, diag, "fuzz");
  (void)terrascope::parse_gprmc(std::string_view(reinterpret_cast<const char*>(data), size), diag, "fuzz");

  terrascope::VelodyneDecoderConfig config;
  config.fallback_model = size % 2 == 0 ? terrascope::VelodyneModel::kHdl32e : terrascope::VelodyneModel::kVlp16;
  config.max_sweep_firings = 100;
  terrascope::VelodyneDecoder decoder(config);
  std::int64_t capture_ns = 1'453'363'200'000'000'000;  // 2016-01-21 08:00 UTC
  for (std::size_t at = 0; at < size; at += terrascope::velodyne::kDataPacketBytes) {
    const auto packet = bytes.subspan(at, std::min(terrascope::velodyne::kDataPacketBytes, size - at));
    for (const auto& sweep : decoder.push(packet, capture_ns)) check_sweep(sweep);
    capture_ns += 553'000;
  }
  if (const auto last = decoder.flush()) check_sweep(*last);
  return 0;
}
