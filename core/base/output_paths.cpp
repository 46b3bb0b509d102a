#include "core/base/output_paths.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/base/error.hpp"
#include "core/base/file_sync.hpp"

namespace terrascope {
namespace fs = std::filesystem;

namespace {

fs::path normal(const fs::path& p) {
  std::error_code ec;
  const fs::path absolute = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? p.lexically_normal() : absolute;
}

// Whether `inner` is `outer` or lies below it.
bool within(const fs::path& inner, const fs::path& outer) {
  const fs::path a = normal(inner), b = normal(outer);
  auto i = a.begin();
  for (auto j = b.begin(); j != b.end(); ++j, ++i) {
    if (j->empty()) continue;  // a trailing separator
    if (i == a.end() || *i != *j) return false;
  }
  return true;
}

void refuse_inside_inputs(const fs::path& out, std::span<const fs::path> inputs) {
  for (const fs::path& in : inputs) {
    if (!in.empty() && within(out, in)) {
      throw IoError(out.string() + ": inside the input " + in.string() + " (the output would change what is read)");
    }
  }
}

// Makes and removes a file in `folder`: the one test of "can write here" that also holds for
// read-only file systems and full disks.
void probe_writable(const fs::path& folder) {
  const fs::path probe = folder / (".terrascope-write-test-" + std::to_string(::getpid()));
  std::ofstream out(probe);
  if (!out) throw IoError(folder.string() + ": cannot write here: " + std::strerror(errno));
  out.close();
  std::error_code ec;
  fs::remove(probe, ec);
}

}  // namespace

void prepare_output_folder(const fs::path& folder, std::span<const fs::path> inputs, bool force,
                           std::span<const std::string> outputs) {
  refuse_inside_inputs(folder, inputs);
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec)) {
    throw IoError(folder.string() + ": a file, not a folder (the outputs need a folder)");
  }
  fs::create_directories(folder, ec);
  if (ec) throw IoError(folder.string() + ": cannot create the output folder: " + ec.message());
  if (!fs::is_empty(folder, ec)) {
    if (!force) {
      throw IoError(folder.string() +
                    ": not empty (an earlier run's outputs?): give an empty or new folder, or --force to replace "
                    "what this program writes there");
    }
    for (const std::string& name : outputs) fs::remove_all(folder / name, ec);
  }
  probe_writable(folder);
}

void check_output_file(const fs::path& file, std::span<const fs::path> inputs) {
  refuse_inside_inputs(file, inputs);
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw IoError(file.string() + ": a folder, not a file");
  const fs::path parent = folder_of(file);
  fs::create_directories(parent, ec);
  if (ec || !fs::is_directory(parent)) {
    throw IoError(file.string() + ": cannot create its folder " + parent.string() + (ec ? ": " + ec.message() : ""));
  }
  if (fs::exists(file, ec) && ::access(file.c_str(), W_OK) != 0) {
    throw IoError(file.string() + ": cannot write: " + std::strerror(errno));
  }
  probe_writable(parent);
}

}  // namespace terrascope
