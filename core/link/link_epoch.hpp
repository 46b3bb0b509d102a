#pragma once
// The session number ("epoch") an end of the robot link starts with (docs/link-security.md): one
// more than the last it started with, kept in a small state file so that it rises across
// restarts, and never below the clock's microseconds since the Unix epoch, so that it still
// rises when the state file is lost. Every message an end signs names its epoch; the other end
// takes only the current one, so nothing captured before a restart is accepted after it.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace terrascope {

struct LinkEpoch {
  std::uint64_t epoch = 0;
  std::string warning;  // the state file was unreadable (named) and the clock gave the epoch
};

// Reads the state file (absent: a first start), writes the new epoch to it atomically (a
// temporary file flushed to disk, renamed over it) and returns it. IoError when the new epoch
// cannot be written (an epoch not kept could be used again). `clock` gives ns since the epoch.
LinkEpoch next_link_epoch(const std::filesystem::path& state_file, const std::function<std::int64_t()>& clock);

// Without a state file (an end whose key lives only in memory, as the application's embedded
// robot): the clock's microseconds since the Unix epoch, which a restart cannot repeat.
std::uint64_t link_epoch_from_clock(const std::function<std::int64_t()>& clock);

}  // namespace terrascope
