#pragma once
// Which source reads a path (docs/architecture.md §7): the one answer for the command line, the
// application and the tests. A path is one of the input kinds below; anything else is refused
// with a message that lists them, or says that the path does not exist.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "core/base/error.hpp"
#include "core/sensors/batch_source.hpp"

namespace terrascope {

enum class InputKind : std::uint8_t {
  kKittiRaw,         // a KITTI raw drive folder; a simulator recording is one
  kLinkRecording,    // a robot link recording folder
  kVelodyneCapture,  // a pcap / pcapng capture of a Velodyne's UDP packets
  kMap,              // a map file (.terrain): not a log, it is shown from the store
};

struct InputKindInfo {
  InputKind kind;
  std::string_view name;  // "Velodyne capture": what messages and summaries call it
  std::string_view what;  // how a user recognises one, for messages and help
  bool cameras;           // whether it can hold camera images (a capture holds only the LiDAR's)
};

const std::array<InputKindInfo, 4>& input_kinds();
const InputKindInfo& input_kind_info(InputKind kind);
// Every kind, as one phrase: "a KITTI raw drive folder (…), …, or a map file (.terrain)".
std::string accepted_inputs();
// The kinds that are logs (all but the map file), as one phrase, for the commands that map logs.
std::string accepted_logs();

// A path that is no input Terrascope reads.
class InputError : public Error {
 public:
  using Error::Error;
};

// What `path` is, from what it holds (folders: their files; files: their first bytes, then their
// extension). InputError "PATH does not exist" or "PATH: not an input Terrascope reads (…)".
InputKind identify_input(const std::filesystem::path& path);

struct SourceOptions {
  bool load_images = true;                  // read the camera images where the log has them
  std::function<void(double)> on_progress;  // the fraction read while a capture is indexed
};

// The source that plays the log at `path` (identified as above). A map file is no log: InputError
// saying so. The sources' own errors (IoError, ParseError, …) pass through.
std::unique_ptr<BatchSource> open_log(const std::filesystem::path& path, const SourceOptions& options = {});
std::unique_ptr<BatchSource> open_log(InputKind kind, const std::filesystem::path& path,
                                      const SourceOptions& options = {});

}  // namespace terrascope
