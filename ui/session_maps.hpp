#pragma once
// The application's session maps: every log it plays is mapped into a map file of its own in the
// cache (…/sessions/NAME-PID.terrain, with SQLite's -wal and -shm beside it while open), removed
// when the session closes. A run that was killed leaves its files behind; the next run removes
// those of processes that no longer exist.

#include <cstddef>
#include <filesystem>

namespace terrascope::ui {

// The map files (and their -wal / -shm) in `folder` named for a process that is not running.
// Returns how many maps were removed.
std::size_t remove_orphaned_session_maps(const std::filesystem::path& folder);

}  // namespace terrascope::ui
