// Outputs are checked before the work (core/base/output_paths.hpp): a folder is made or must be
// empty (with --force, what the program writes there is replaced and the rest kept), never a
// file, never inside an input; a file's folder is made, and a folder is no file; a folder one may
// not write is refused saying so.

#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/base/error.hpp"
#include "core/base/output_paths.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

class OutputPaths : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("terrascope_outputs_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static void touch(const fs::path& p) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << "x";
  }
  static std::string refusal(const std::function<void()>& f) {
    try {
      f();
    } catch (const IoError& e) {
      return e.what();
    }
    return "(accepted)";
  }
  static std::size_t entries(const fs::path& d) {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
  }
  fs::path dir_;
  const std::vector<std::string> outputs_{"voxels.ply", "textures", "summary.json"};
};

TEST_F(OutputPaths, AMissingFolderIsMadeAndAnEmptyOneTaken) {
  prepare_output_folder(dir_ / "a" / "b", {}, false, outputs_);
  EXPECT_TRUE(fs::is_directory(dir_ / "a" / "b"));
  prepare_output_folder(dir_ / "a" / "b", {}, false, outputs_);  // still empty: the probe left nothing
  EXPECT_EQ(entries(dir_ / "a" / "b"), 0U);
}

TEST_F(OutputPaths, AFolderThatHoldsSomethingIsRefusedAndLeftAsItWas) {
  touch(dir_ / "out" / "voxels.ply");
  touch(dir_ / "out" / "textures" / "node_0_0.jpg");
  const std::string message = refusal([&] { prepare_output_folder(dir_ / "out", {}, false, outputs_); });
  EXPECT_NE(message.find("out: not empty"), std::string::npos) << message;
  EXPECT_NE(message.find("--force"), std::string::npos) << message;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "voxels.ply"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "textures" / "node_0_0.jpg"));
}

TEST_F(OutputPaths, ForceReplacesOnlyWhatTheProgramWrites) {
  touch(dir_ / "out" / "voxels.ply");
  touch(dir_ / "out" / "textures" / "node_0_0.jpg");
  touch(dir_ / "out" / "notes.txt");
  prepare_output_folder(dir_ / "out", {}, true, outputs_);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "voxels.ply"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "textures"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "notes.txt"));
  EXPECT_EQ(entries(dir_ / "out"), 1U);
}

TEST_F(OutputPaths, AFileIsNoFolderAndAFolderNoFile) {
  touch(dir_ / "summary.json");
  EXPECT_NE(refusal([&] { prepare_output_folder(dir_ / "summary.json", {}, false, outputs_); })
                .find("summary.json: a file, not a folder"),
            std::string::npos);
  EXPECT_NE(refusal([&] { prepare_output_folder(dir_ / "summary.json" / "sub", {}, false, outputs_); })
                .find("cannot create the output folder"),
            std::string::npos);
  fs::create_directories(dir_ / "out.json");
  EXPECT_NE(refusal([&] { check_output_file(dir_ / "out.json", {}); }).find("out.json: a folder, not a file"),
            std::string::npos);
  EXPECT_NE(refusal([&] { check_output_file(dir_ / "summary.json" / "top.png", {}); }).find("cannot create its folder"),
            std::string::npos);
  check_output_file(dir_ / "new" / "top.png", {});  // its folder is made; the file is not
  EXPECT_TRUE(fs::is_directory(dir_ / "new"));
  EXPECT_FALSE(fs::exists(dir_ / "new" / "top.png"));
}

TEST_F(OutputPaths, NothingIsWrittenIntoAnInput) {
  const fs::path drive = dir_ / "drive20";
  touch(drive / "oxts" / "timestamps.txt");
  const std::vector<fs::path> inputs{drive};
  for (const fs::path& out : {drive, drive / "out", fs::path(drive.string() + "/./out/..")}) {
    const std::string message = refusal([&] { prepare_output_folder(out, inputs, true, outputs_); });
    EXPECT_NE(message.find("inside the input " + drive.string()), std::string::npos) << out << ": " << message;
  }
  EXPECT_NE(refusal([&] { check_output_file(drive / "summary.json", inputs); }).find("inside the input"),
            std::string::npos);
  const fs::path capture = dir_ / "drive.pcap";
  touch(capture);
  const std::vector<fs::path> capture_input{capture};
  EXPECT_NE(refusal([&] { check_output_file(capture, capture_input); }).find("inside the input"), std::string::npos);
  // A sibling whose name begins like the input's is not inside it.
  prepare_output_folder(dir_ / "drive20-out", inputs, false, outputs_);
  EXPECT_TRUE(fs::is_directory(dir_ / "drive20-out"));
}

// A folder one may not write: both checks say "Permission denied" before any work. Root writes
// anything, so when the tests run as root (CI does) the checks run in a child that has become
// the unprivileged user nobody.
TEST_F(OutputPaths, AFolderOneMayNotWriteIsRefusedSayingPermissionDenied) {
  const fs::path locked = dir_ / "locked";
  fs::create_directories(locked);
  fs::permissions(locked, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
  const bool root = ::geteuid() == 0;
  if (!root) fs::permissions(locked, fs::perms::owner_write, fs::perm_options::remove);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (root && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(10);
    int failed = 0;
    const std::vector<fs::path> no_inputs;
    const std::string folder = refusal([&] { prepare_output_folder(locked, no_inputs, false, {}); });
    if (folder.find(locked.string() + ": cannot write here: Permission denied") == std::string::npos) {
      std::fprintf(stderr, "folder: %s\n", folder.c_str());
      failed |= 1;
    }
    const std::string file = refusal([&] { check_output_file(locked / "drive.terrain", no_inputs); });
    if (file.find(locked.string() + ": cannot write here: Permission denied") == std::string::npos) {
      std::fprintf(stderr, "file: %s\n", file.c_str());
      failed |= 2;
    }
    ::_exit(failed);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  fs::permissions(locked, fs::perms::owner_all);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_NE(WEXITSTATUS(status), 10) << "could not become nobody";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the folder check, 2: the file check said something else (stderr above)";
  EXPECT_TRUE(fs::is_empty(locked));  // nothing left behind
}

}  // namespace
}  // namespace terrascope
