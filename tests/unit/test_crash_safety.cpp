// Crash safety for real: `terrascope-cli build --map` runs in a child process and is killed
// with SIGKILL at random points; the map must reopen, pass verify, and hold every batch the
// child reported durable before it died. Each round continues the same map (so a restart after
// a crash is exercised too, and its revisit of the same streets must add no duplicate voxels).

#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <iterator>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/store/map_store.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct ChildRun {
  std::vector<std::int64_t> durable;     // batch indices reported durable, in order
  std::string err;                       // its standard error
  std::vector<double> durable_at_s;      // when each line arrived, seconds after the child started
  bool killed = false;
  int status = 0;
};

// Runs the CLI with `args`, kills it with SIGKILL `kill_after_s` after its first "durable N"
// line (if still running; start-up — the simulated world, the first batches held back for
// their navigation — takes a few seconds that vary with the machine's load), and collects
// those lines. `give_up_s` counts from the start.
// `file_size_limit` > 0 runs the child under RLIMIT_FSIZE (a full disk, without privileges).
ChildRun run_and_kill(const std::vector<std::string>& args, double kill_after_s, double give_up_s,
                      rlim_t file_size_limit = 0, const fs::path& err_file = "/dev/null") {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe");
  const auto start = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(err, STDERR_FILENO);
    ::close(fds[0]);
    if (file_size_limit > 0) {
      std::signal(SIGXFSZ, SIG_IGN);  // stays ignored across exec: writes fail with EFBIG
      const rlimit limit{file_size_limit, file_size_limit};
      ::setrlimit(RLIMIT_FSIZE, &limit);
    }
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(TERRASCOPE_CLI));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(TERRASCOPE_CLI, argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  ChildRun run;
  std::string pending;
  auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  bool open = true;
  while (open) {
    if (!run.killed && !run.durable_at_s.empty() && seconds() >= run.durable_at_s.front() + kill_after_s) {
      ::kill(pid, SIGKILL);
      run.killed = true;
    }
    if (seconds() > give_up_s) {
      ::kill(pid, SIGKILL);
      run.killed = true;
    }
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char buffer[4096];
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n <= 0) {
      open = false;
      break;
    }
    pending.append(buffer, static_cast<std::size_t>(n));
    for (std::size_t eol; (eol = pending.find('\n')) != std::string::npos;) {
      const std::string line = pending.substr(0, eol);
      pending.erase(0, eol + 1);
      if (line.rfind("durable ", 0) == 0) {
        run.durable.push_back(std::stoll(line.substr(8)));
        run.durable_at_s.push_back(seconds());
      }
    }
  }
  ::close(fds[0]);
  ::waitpid(pid, &run.status, 0);
  if (err_file != "/dev/null") {
    std::ifstream in(err_file);
    run.err.assign(std::istreambuf_iterator<char>(in), {});
  }
  return run;
}

TEST(CrashSafety, SigkillAtRandomPointsLosesNoDurableBatch) {
  const fs::path dir = fs::temp_directory_path() / ("terrascope_crash_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path map = dir / "crash.terrain";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(map.string() + suffix);

  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> when(0.5, 5.0);  // after the first durable batch
  std::vector<std::int64_t> all_durable;
  for (int round = 0; round < 3; ++round) {
    const double kill_at = when(rng);
    const ChildRun run =
        run_and_kill({"build", "--sim", "30", "--map", map.string(), "--texture", "cpu"}, kill_at, 120.0);
    SCOPED_TRACE("round " + std::to_string(round) + ", killed " + std::to_string(kill_at) + " s after the first durable batch");
    ASSERT_TRUE(run.killed) << "the child ended before the kill (status " << run.status << ")";
    ASSERT_TRUE(WIFSIGNALED(run.status) && WTERMSIG(run.status) == SIGKILL);
    ASSERT_GE(run.durable.size(), 3U) << "the child reported too little before the kill to test anything";
    // Every batch reported, in order. (How soon each report comes is a speed, not a promise: it
    // is not asserted here — under ThreadSanitizer on a loaded machine a gap of 1.7 s was seen.)
    for (std::size_t i = 1; i < run.durable.size(); ++i) EXPECT_EQ(run.durable[i], run.durable[i - 1] + 1);
    all_durable.insert(all_durable.end(), run.durable.begin(), run.durable.end());

    // The map reopens, verifies, and holds every batch reported durable (and this round's
    // batches continue the numbering of the rounds before).
    const MapStore store(map, MapOpen::kView);
    const VerifyReport report = store.verify();
    for (const std::string& p : report.problems) ADD_FAILURE() << p;
    std::vector<std::int64_t> stored;
    for (const BatchPose& b : store.trajectory()) stored.push_back(b.index);
    for (const std::int64_t d : all_durable) {
      EXPECT_TRUE(std::binary_search(stored.begin(), stored.end(), d)) << "durable batch " << d << " is missing";
    }
    EXPECT_GE(stored.back(), all_durable.back());
  }
}

// A disk that fills up during a build: the build stops with a clear error naming the map, and
// the map keeps every batch reported durable before and verifies.
TEST(CrashSafety, AFullDiskStopsTheBuildWithAClearErrorAndKeepsTheMap) {
  const fs::path dir = fs::temp_directory_path() / ("terrascope_full_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path map = dir / "full.terrain";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(map.string() + suffix);
  const ChildRun run = run_and_kill({"build", "--sim", "30", "--map", map.string(), "--texture", "cpu"}, 300.0, 300.0,
                                    rlim_t{12} << 20, dir / "stderr.txt");
  ASSERT_FALSE(run.killed);
  ASSERT_TRUE(WIFEXITED(run.status));
  EXPECT_EQ(WEXITSTATUS(run.status), 1) << run.err;
  EXPECT_NE(run.err.find(map.string()), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("full"), std::string::npos) << run.err;
  ASSERT_FALSE(run.durable.empty()) << "the limit left no room for a single batch: " << run.err;

  const MapStore store(map, MapOpen::kView);
  const VerifyReport report = store.verify();
  for (const std::string& p : report.problems) ADD_FAILURE() << p;
  std::vector<std::int64_t> stored;
  for (const BatchPose& b : store.trajectory()) stored.push_back(b.index);
  for (const std::int64_t d : run.durable) EXPECT_TRUE(std::binary_search(stored.begin(), stored.end(), d)) << d;
}

}  // namespace
}  // namespace terrascope
