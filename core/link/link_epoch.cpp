#include "core/link/link_epoch.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

#include "core/base/error.hpp"
#include "core/base/file_sync.hpp"
#include "core/link/replay_window.hpp"

namespace terrascope {
namespace {

// The epoch the file holds: nothing when it is absent, or a warning when it does not hold one.
std::optional<std::uint64_t> read_epoch(const std::filesystem::path& path, std::string& warning) {
  std::ifstream in(path);
  if (!in) {
    if (std::filesystem::exists(path)) warning = path.string() + ": the link's state cannot be read";
    return std::nullopt;
  }
  std::string text;
  std::getline(in, text, '\0');
  std::uint64_t value = 0;
  std::istringstream parse(text);
  std::string rest;
  if (!(parse >> value) || (parse >> rest) || value >= kMaxLinkCounter) {
    warning = path.string() + ": the link's state holds no epoch";
    return std::nullopt;
  }
  return value;
}

// fsync of a file written through a stream, which gives no descriptor of its own.
void sync_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::uint64_t link_epoch_from_clock(const std::function<std::int64_t()>& clock) {
  return static_cast<std::uint64_t>(std::max<std::int64_t>(clock() / 1000, 1));
}

LinkEpoch next_link_epoch(const std::filesystem::path& state_file, const std::function<std::int64_t()>& clock) {
  LinkEpoch out;
  const std::optional<std::uint64_t> last = read_epoch(state_file, out.warning);
  out.epoch = std::max(last.value_or(0) + 1, link_epoch_from_clock(clock));
  if (!out.warning.empty()) out.warning += ": the clock gave the epoch";
  const std::filesystem::path temp = state_file.string() + ".new";
  {
    std::ofstream o(temp, std::ios::trunc);
    o << out.epoch << "\n";
    o.flush();
    if (!o) throw IoError(temp.string() + ": cannot write the link's state");
  }
  sync_file(temp);
  std::error_code ec;
  std::filesystem::rename(temp, state_file, ec);
  if (ec) throw IoError(state_file.string() + ": cannot write the link's state: " + ec.message());
  sync_folder(folder_of(state_file));
  return out;
}

}  // namespace terrascope
