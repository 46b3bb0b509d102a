// Fuzz target: arbitrary bytes as the robot's TCP stream, fed in uneven pieces — as a recording's
// stream.bin (untagged) and as a connection after its handshake (every frame tagged, opened with
// the seeds' connection key): frames come out whole or the stream is refused with a ParseError;
// a frame's tag verifies or is refused with an AuthError; camera frames, status and profiles in
// it decode or are refused with their own errors, never anything else.
#include <cmath>
#include <cstdlib>
#include <span>
#include <string_view>

#include "core/base/error.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/robot_stream.hpp"
#include "tests/fuzz/link_session_input.hpp"

namespace {

void decode(const terrascope::StreamFrame& frame) {
  using namespace terrascope;
  if (frame.payload.size() > kMaxStreamPayloadBytes) std::abort();
  if (frame.type == StreamFrameType::kStatus) {
    Diagnostics diag;
    const auto r = decode_robot_status(frame.payload, diag, "fuzz");
    if (r && !std::isfinite(r->speed_mps)) std::abort();
  } else if (frame.type == StreamFrameType::kCameraJpeg) {
    Diagnostics diag;
    const auto f = decode_camera_frame(frame.payload, diag, "fuzz");
    if (!f && diag.total() != 1) std::abort();
    if (f && (f->camera_index < 0 || f->camera_index > 255 || f->jpeg.size() + 16 != frame.payload.size())) std::abort();
  } else if (frame.type == StreamFrameType::kProfile) {
    try {
      (void)parse_robot_profile(std::string_view(reinterpret_cast<const char*>(frame.payload.data()), frame.payload.size()),
                                "fuzz");
    } catch (const ConfigError&) {
    }
  } else {
    std::abort();  // a handshake frame is never a data frame
  }
}

// Feeds the bytes in pieces of 1, 4, 13, … bytes; each frame to `take`.
template <typename Take>
void feed(terrascope::RobotStreamReader& reader, std::span<const std::byte> bytes, Take take) {
  std::size_t at = 0, piece = 1;
  try {
    while (at < bytes.size()) {
      const std::size_t n = std::min(piece, bytes.size() - at);
      reader.feed(bytes.subspan(at, n));
      at += n;
      piece = piece * 3 + 1;
      while (auto frame = reader.next()) take(*frame);
    }
  } catch (const terrascope::ParseError&) {
  } catch (const terrascope::AuthError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace terrascope;
  const auto bytes = std::as_bytes(std::span(data, size));
  RobotStreamReader recording;
  feed(recording, bytes, [](const StreamFrame& f) { decode(f); });
  RobotStreamReader link(RobotStreamReader::Mode::kLink);
  link.expect_tags();
  StreamSealer frames = fuzz::stream_sealer();
  feed(link, bytes, [&](const StreamFrame& f) {
    frames.open(f);  // AuthError unless the tag is the connection's
    decode(f);
  });
  // The same bytes as a whole profile text.
  try {
    (void)parse_robot_profile(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const ConfigError&) {
  }
  return 0;
}
