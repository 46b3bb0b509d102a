// Fuzz target: arbitrary bytes as a capture file read from memory, every datagram decoded as
// the Velodyne source would.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/base/error.hpp"
#include "core/logs/pcap_reader.hpp"
#include "core/sensors/velodyne_decoder.hpp"
#include "core/sensors/velodyne_packet.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span(data, size));
  try {
    auto reader = terrascope::PcapReader::from_memory(std::vector<std::byte>(bytes.begin(), bytes.end()), "fuzz.pcap",
                                                      {.ports = {}});
    terrascope::VelodyneDecoder decoder;
    terrascope::Diagnostics diag;
    while (const auto d = reader.next()) {
      if (d->dst_port == terrascope::velodyne::kPositionPort) {
        (void)terrascope::decode_position_packet(d->payload, diag, "fuzz");
      } else {
        (void)decoder.push(d->payload, d->capture_ns);
      }
    }
    (void)decoder.flush();
  } catch (const terrascope::Error&) {
  }
  return 0;
}
