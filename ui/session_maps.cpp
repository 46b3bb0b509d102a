#include "ui/session_maps.hpp"

#include <sys/types.h>

#include <cerrno>
#include <charconv>
#include <csignal>
#include <optional>
#include <string>
#include <system_error>

#include "core/store/map_store.hpp"

namespace terrascope::ui {
namespace {

// The PID of NAME-PID.terrain, if the file is named so.
std::optional<pid_t> owner_of(const std::filesystem::path& file) {
  if (file.extension() != ".terrain") return std::nullopt;
  const std::string stem = file.stem().string();
  const auto dash = stem.rfind('-');
  if (dash == std::string::npos || dash + 1 == stem.size()) return std::nullopt;
  pid_t pid = 0;
  const char* first = stem.data() + dash + 1;
  const char* last = stem.data() + stem.size();
  const auto [end, ec] = std::from_chars(first, last, pid);
  if (ec != std::errc() || end != last || pid <= 0) return std::nullopt;
  return pid;
}

bool running(pid_t pid) { return ::kill(pid, 0) == 0 || errno == EPERM; }

}  // namespace

std::size_t remove_orphaned_session_maps(const std::filesystem::path& folder) {
  std::error_code ec;
  std::size_t removed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    const std::optional<pid_t> pid = owner_of(entry.path());
    if (!pid || running(*pid)) continue;
    remove_map_files(entry.path());
    ++removed;
  }
  return removed;
}

}  // namespace terrascope::ui
