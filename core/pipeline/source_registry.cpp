#include "core/pipeline/source_registry.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <vector>

#include "core/link/link_recording.hpp"
#include "core/logs/kitti_raw_reader.hpp"
#include "core/logs/velodyne_pcap_source.hpp"

namespace terrascope {

namespace {

constexpr std::array<InputKindInfo, 4> kKinds{{
    {InputKind::kKittiRaw, "KITTI raw drive",
     "a KITTI raw drive folder (velodyne_points/ and oxts/; a simulator recording is one)", true},
    {InputKind::kLinkRecording, "robot link recording", "a robot link recording folder (profile.toml and link.pcap)",
     true},
    {InputKind::kVelodyneCapture, "Velodyne capture", "a Velodyne capture (.pcap or .pcapng)", false},
    {InputKind::kMap, "map file", "a map file (.terrain)", true},
}};

std::string lower_extension(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// The first bytes of the file, as many as there are up to 16.
std::string first_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot be read");
  std::string head(16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return head;
}

bool is_capture_magic(const std::string& head) {
  if (head.size() < 4) return false;
  static constexpr std::array<std::array<unsigned char, 4>, 5> kMagic{{
      {0xd4, 0xc3, 0xb2, 0xa1},  // pcap, microseconds, little-endian
      {0xa1, 0xb2, 0xc3, 0xd4},  // pcap, microseconds, big-endian
      {0x4d, 0x3c, 0xb2, 0xa1},  // pcap, nanoseconds, little-endian
      {0xa1, 0xb2, 0x3c, 0x4d},  // pcap, nanoseconds, big-endian
      {0x0a, 0x0d, 0x0d, 0x0a},  // pcapng section header block
  }};
  return std::any_of(kMagic.begin(), kMagic.end(),
                     [&](const auto& m) { return std::memcmp(head.data(), m.data(), m.size()) == 0; });
}

bool is_sqlite_magic(const std::string& head) {
  static constexpr char kSqlite[] = "SQLite format 3";  // and its NUL: 16 bytes
  return head.size() == sizeof kSqlite && std::memcmp(head.data(), kSqlite, sizeof kSqlite) == 0;
}

[[noreturn]] void refuse(const std::filesystem::path& path, const std::string& why) {
  throw InputError(path.string() + " is not a log (" + why + "). Terrascope reads " + accepted_inputs() + ".");
}

}  // namespace

const std::array<InputKindInfo, 4>& input_kinds() { return kKinds; }

const InputKindInfo& input_kind_info(InputKind kind) {
  return kKinds[static_cast<std::size_t>(kind)];
}

namespace {

std::string phrase(bool with_map) {
  std::vector<std::string_view> parts;
  for (const InputKindInfo& k : kKinds) {
    if (with_map || k.kind != InputKind::kMap) parts.push_back(k.what);
  }
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) s += i + 1 == parts.size() ? ", or " : ", ";
    s += parts[i];
  }
  return s;
}

}  // namespace

std::string accepted_inputs() { return phrase(true); }
std::string accepted_logs() { return phrase(false); }

InputKind identify_input(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) throw InputError(path.string() + " does not exist");
  if (std::filesystem::is_directory(status)) {
    if (is_link_recording(path)) return InputKind::kLinkRecording;
    if (std::filesystem::is_directory(path / "velodyne_points", ec) || std::filesystem::is_directory(path / "oxts", ec)) {
      return InputKind::kKittiRaw;
    }
    refuse(path, "a folder with neither velodyne_points/ nor oxts/, nor profile.toml and link.pcap");
  }
  if (!std::filesystem::is_regular_file(status)) refuse(path, "neither a file nor a folder");
  const std::string head = first_bytes(path);
  if (is_sqlite_magic(head)) return InputKind::kMap;
  if (is_capture_magic(head)) return InputKind::kVelodyneCapture;
  // A file whose bytes are not yet a map or a capture (empty, cut short): its name decides, and
  // its reader says what is wrong with it.
  const std::string ext = lower_extension(path);
  if (ext == ".terrain") return InputKind::kMap;
  if (ext == ".pcap" || ext == ".pcapng") return InputKind::kVelodyneCapture;
  refuse(path, "a file that is neither a pcap capture nor a map");
}

std::unique_ptr<BatchSource> open_log(const std::filesystem::path& path, const SourceOptions& options) {
  return open_log(identify_input(path), path, options);
}

std::unique_ptr<BatchSource> open_log(InputKind kind, const std::filesystem::path& path, const SourceOptions& options) {
  switch (kind) {
    case InputKind::kKittiRaw:
      return std::make_unique<KittiRawReader>(path, KittiReaderOptions{.load_images = options.load_images});
    case InputKind::kLinkRecording:
      return std::make_unique<LinkRecordingSource>(path);
    case InputKind::kVelodyneCapture: {
      PcapSourceOptions pcap;
      pcap.on_index_progress = options.on_progress;
      return std::make_unique<VelodynePcapSource>(path, pcap);
    }
    case InputKind::kMap:
      break;
  }
  throw InputError(path.string() + ": a map file, not a log: open it in terrascope to view it, or export it with "
                                   "`terrascope-cli export`");
}

}  // namespace terrascope
