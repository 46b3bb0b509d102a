#pragma once
// What the three programs (terrascope, terrascope-cli, terrascope-sim) share around their
// work: one command-line parse with the exit codes the README documents, suggestions for a
// mistyped option or subcommand, and one report of anything that escapes the work.
//   0  done                     1  failed: the program says why (bad input, a file it cannot write…)
//   2  a usage error            3  an internal error (a bug: please report it)

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/base/error.hpp"

namespace terrascope::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitInternal = 3;

namespace detail {

inline std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0U : 1U)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The names a user could have meant on the command line that failed: the options of the
// deepest subcommand given (or of the program) and, where none was given, the subcommands.
inline std::vector<std::string> known_names(const CLI::App& app) {
  const CLI::App* deepest = &app;
  for (bool deeper = true; deeper;) {
    deeper = false;
    for (const CLI::App* sub : deepest->get_subcommands()) {
      deepest = sub;
      deeper = true;
      break;
    }
  }
  std::vector<std::string> names;
  for (const CLI::Option* o : deepest->get_options()) {
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
  }
  if (deepest == &app) {
    for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
  }
  return names;
}

// "did you mean …?" for each word the parser did not expect that is close to a known name.
inline std::string suggestions(const CLI::App& app, const std::vector<std::string>& unexpected) {
  std::string said;
  const std::vector<std::string> names = known_names(app);
  for (std::string word : unexpected) {
    if (const auto eq = word.find('='); eq != std::string::npos) word.resize(eq);
    const std::string* best = nullptr;
    std::size_t best_distance = 0;
    for (const std::string& n : names) {
      const std::size_t d = edit_distance(word, n);
      if (best == nullptr || d < best_distance) best = &n, best_distance = d;
    }
    if (best != nullptr && best_distance > 0 && best_distance <= std::max<std::size_t>(2, word.size() / 3)) {
      said += word + ": did you mean " + *best + "?\n";
    }
  }
  return said;
}

}  // namespace detail

// Parses the command line. Nothing: go on. Otherwise the exit code: 0 after --help, 2 after a
// usage error, which is printed with the suggestions and a pointer to --help.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s\n", app.get_name().c_str(), e.what());
    std::fputs(detail::suggestions(app, app.remaining(true)).c_str(), stderr);
    std::fprintf(stderr, "Run with --help for the options.\n");
    return kExitUsage;
  }
  return std::nullopt;
}

// Runs the program's work and reports whatever escapes it: terrascope::Error as "error: …"
// (exit 1), anything else as "internal error: …" (exit 3). A file-size limit (ulimit -f) would
// kill the program with SIGXFSZ and no word: ignored, the write fails instead (EFBIG) and the
// writer reports it naming the file.
inline int run_reporting(const std::function<int()>& work) {
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    return work();
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitFailed;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return kExitInternal;
  } catch (...) {
    std::fprintf(stderr, "internal error: an exception of unknown type\n");
    return kExitInternal;
  }
}

}  // namespace terrascope::cli
