#pragma once
// Making a write survive a power loss: a file's bytes, and the folder entry that names it.

#include <filesystem>

namespace terrascope {

// fsync of the folder, so that a file just created or renamed in it is still named after a
// power loss. Best effort: a folder that cannot be opened (or a file system without fsync on
// folders) leaves the entry to the next sync the system makes.
void sync_folder(const std::filesystem::path& folder);

// The folder a file lies in, "." for a bare name.
std::filesystem::path folder_of(const std::filesystem::path& file);

}  // namespace terrascope
