#include "core/link/link_key.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openssl/rand.h>

#include "core/base/error.hpp"
#include "core/base/file_sync.hpp"

namespace terrascope {
namespace {

std::string errno_text() { return std::strerror(errno); }

void check_size(const std::filesystem::path& path, std::size_t bytes) {
  if (bytes < kMinLinkKeyBytes || bytes > kMaxLinkKeyBytes) {
    throw ConfigError(path.string() + ": a link key is " + std::to_string(kMinLinkKeyBytes) + " to " +
                      std::to_string(kMaxLinkKeyBytes) + " bytes, this one " + std::to_string(bytes));
  }
}

// Closes a descriptor on every path out.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::vector<std::uint8_t> make_link_key() {
  std::vector<std::uint8_t> key(32);
  if (RAND_bytes(key.data(), static_cast<int>(key.size())) != 1) throw Error("no random bytes for a link key");
  return key;
}

std::vector<std::uint8_t> read_link_key(const std::filesystem::path& path) {
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY)};
  if (f.fd < 0) throw IoError(path.string() + ": cannot read the link key: " + errno_text());
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) throw IoError(path.string() + ": cannot read the link key: " + errno_text());
  if (!S_ISREG(st.st_mode)) throw IoError(path.string() + ": the link key is not a regular file");
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777U));
    throw ConfigError(path.string() + ": the link key may be read or changed by others (mode " + mode +
                      "): refused; `chmod 600 " + path.string() + "` if it is still secret, else make a new key");
  }
  check_size(path, static_cast<std::size_t>(st.st_size));
  std::vector<std::uint8_t> key(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < key.size()) {
    const ssize_t n = ::read(f.fd, key.data() + got, key.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw IoError(path.string() + ": cannot read the link key: " + (n < 0 ? errno_text() : "cut short"));
    got += static_cast<std::size_t>(n);
  }
  return key;
}

void write_link_key(const std::filesystem::path& path, std::span<const std::uint8_t> key) {
  check_size(path, key.size());
  const std::filesystem::path folder = folder_of(path);
  std::string temp = (folder / ("." + path.filename().string() + ".XXXXXX")).string();
  Fd f{::mkstemp(temp.data())};  // O_EXCL, mode 0600 whatever the umask
  if (f.fd < 0) throw IoError(path.string() + ": cannot create the link key: " + errno_text());
  struct Unlink {
    const std::string& name;
    ~Unlink() { ::unlink(name.c_str()); }
  } unlink_temp{temp};
  std::size_t put = 0;
  while (put < key.size()) {
    const ssize_t n = ::write(f.fd, key.data() + put, key.size() - put);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw IoError(path.string() + ": cannot write the link key: " + errno_text());
    put += static_cast<std::size_t>(n);
  }
  if (::fsync(f.fd) != 0) throw IoError(path.string() + ": cannot write the link key: " + errno_text());
  // link() never replaces: a key that exists stays as it is.
  if (::link(temp.c_str(), path.c_str()) != 0) {
    if (errno == EEXIST) throw IoError(path.string() + ": a file of that name exists already; a link key is never overwritten");
    throw IoError(path.string() + ": cannot create the link key: " + errno_text());
  }
  sync_folder(folder);
}

}  // namespace terrascope
