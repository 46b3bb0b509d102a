#pragma once
// Writing the CLI's text outputs (summaries, scores): a file that cannot be written is an
// IoError naming it, which main() reports with exit code 1.

#include <filesystem>
#include <fstream>
#include <string>

#include "core/base/error.hpp"

namespace terrascope::cli {

inline void write_text_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text << "\n";
  out.close();
  if (!out) throw IoError(path.string() + ": cannot write");
}

}  // namespace terrascope::cli
