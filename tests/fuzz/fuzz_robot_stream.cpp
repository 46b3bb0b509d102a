// Fuzz target: arbitrary bytes as the robot's TCP stream, fed in uneven pieces: frames come out
// whole or the stream is refused with a ParseError; camera frames and profiles in it decode or
// are refused with their own errors, never anything else.
#include <cmath>
#include <cstdlib>
#include <span>
#include <string_view>

#include "core/base/error.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/robot_stream.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span(data, size));
  terrascope::RobotStreamReader reader;
  std::size_t at = 0, piece = 1;
  try {
    while (at < bytes.size()) {
      const std::size_t n = std::min(piece, bytes.size() - at);
      reader.feed(bytes.subspan(at, n));
      at += n;
      piece = piece * 3 + 1;
      while (auto frame = reader.next()) {
        if (frame->payload.size() > terrascope::kMaxStreamPayloadBytes) std::abort();
        if (frame->type == terrascope::StreamFrameType::kStatus) {
          terrascope::Diagnostics diag;
          const auto r = terrascope::decode_robot_status(frame->payload, diag, "fuzz");
          if (r && !std::isfinite(r->speed_mps)) std::abort();
        } else if (frame->type == terrascope::StreamFrameType::kCameraJpeg) {
          terrascope::Diagnostics diag;
          const auto f = terrascope::decode_camera_frame(frame->payload, diag, "fuzz");
          if (!f && diag.total() != 1) std::abort();
          if (f && (f->camera_index < 0 || f->camera_index > 255 || f->jpeg.size() + 16 != frame->payload.size())) std::abort();
        } else {
          try {
            (void)terrascope::parse_robot_profile(
                std::string_view(reinterpret_cast<const char*>(frame->payload.data()), frame->payload.size()), "fuzz");
          } catch (const terrascope::ConfigError&) {
          }
        }
      }
    }
  } catch (const terrascope::ParseError&) {
  }
  // The same bytes as a whole profile text.
  try {
    (void)terrascope::parse_robot_profile(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const terrascope::ConfigError&) {
  }
  return 0;
}
