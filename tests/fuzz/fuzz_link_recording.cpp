// Fuzz target: arbitrary bytes as a link recording (link_recording_input.hpp: a capture and a
// stream file with a fixed profile), written to a folder and played back as a log: it opens or
// is refused with an Error naming it, and every batch it indexed plays, in time order, with
// images only of the profile's camera size.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>

#include "core/base/error.hpp"
#include "core/link/link_recording.hpp"
#include "tests/fuzz/link_recording_input.hpp"

namespace {

void write(const std::filesystem::path& p, std::span<const std::byte> b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (!out) std::abort();
}

// The recording's folder, one per process, removed at exit.
struct Folder {
  std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("terrascope_fuzz_link_" + std::to_string(::getpid()));
  Folder() {
    std::filesystem::create_directories(path);
    terrascope::write_robot_profile(terrascope::fuzz::link_recording_profile(), path / "profile.toml");
  }
  ~Folder() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

const std::filesystem::path& folder() {
  static const Folder f;
  return f.path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto input = terrascope::fuzz::split_link_recording_input(std::as_bytes(std::span(data, size)));
  write(folder() / "link.pcap", input.pcap);
  write(folder() / "stream.bin", input.stream);
  std::optional<terrascope::LinkRecordingSource> source;
  try {
    source.emplace(folder());
  } catch (const terrascope::Error&) {
    return 0;
  }
  const std::size_t n = std::min<std::size_t>(source->size(), 64);
  for (std::size_t i = 0; i < n; ++i) {
    const terrascope::SensorBatch b = source->read(i);
    if (b.stamp_ns != source->stamp_ns(i) || (i > 0 && b.stamp_ns <= source->stamp_ns(i - 1))) std::abort();
    for (const terrascope::CameraImage& image : b.images) {
      if (image.bgr.cols != 32 || image.bgr.rows != 24) std::abort();
    }
  }
  return 0;
}
