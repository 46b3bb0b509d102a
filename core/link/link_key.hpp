#pragma once
// The robot link's pre-shared key (docs/link-security.md): one per robot, the same bytes on the
// robot and on each operator station that may drive it. It signs every message of the link in
// both directions; it never travels on the link. A key file holds the raw bytes, readable by its
// owner only: it is created that way atomically, and a file that anyone else may read is refused.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace terrascope {

inline constexpr std::size_t kMinLinkKeyBytes = 16;    // shorter is no key
inline constexpr std::size_t kMaxLinkKeyBytes = 4096;  // longer is not a key file

// 32 random bytes from OpenSSL's generator, for a new robot.
std::vector<std::uint8_t> make_link_key();

// Throws IoError (naming the file) when it cannot be read or is not a regular file, and
// ConfigError when its group or others may read or write it (with the chmod that mends it), or it
// holds fewer than kMinLinkKeyBytes or more than kMaxLinkKeyBytes.
std::vector<std::uint8_t> read_link_key(const std::filesystem::path& path);

// Creates `path` holding `key`, mode 0600 from the first byte (never a moment readable by others),
// all of it or nothing: written to a temporary file in the same folder, flushed to disk, then
// linked in under its name. IoError when `path` exists already (a key is never overwritten) or
// cannot be written; ConfigError for a key of the wrong size.
void write_link_key(const std::filesystem::path& path, std::span<const std::uint8_t> key);

}  // namespace terrascope
