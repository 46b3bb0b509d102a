// Which source reads a path (core/pipeline/source_registry.hpp): each kind of input is told from
// what it holds, opens as the reader made for it would open it by hand, and anything else is
// refused with a message that lists the kinds, or says that it does not exist.

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "core/link/link_recording.hpp"
#include "core/logs/kitti_raw_reader.hpp"
#include "core/logs/pcap_writer.hpp"
#include "core/logs/velodyne_pcap_source.hpp"
#include "core/pipeline/source_registry.hpp"
#include "core/store/map_store.hpp"
#include "sim/sim_source.hpp"
#include "kitti_fixture.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

class SourceRegistry : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("terrascope_registry_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name, const std::string& bytes) const {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  // A capture of one simulated second of HDL-32E packets, as `terrascope-sim record --pcap`
  // writes one.
  fs::path capture(const std::string& name) const {
    sim::SimConfig config;
    config.duration_s = 0.3;
    config.render_cameras = false;
    sim::SimSource sim(config);
    PcapWriter writer(dir_ / name);
    for (std::size_t i = 0; i < sim.size(); ++i) {
      (void)sim.read(i);
      for (const auto& p : sim.packets()) writer.write_udp(p.stamp_ns, 2368, 2368, p.payload);
    }
    writer.close();
    return dir_ / name;
  }
  std::string refusal(const fs::path& path) const {
    try {
      (void)identify_input(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(accepted)";
  }
  fs::path dir_;
};

TEST_F(SourceRegistry, AMissingPathSaysItDoesNotExist) {
  EXPECT_EQ(refusal(dir_ / "nowhere"), (dir_ / "nowhere").string() + " does not exist");
  EXPECT_THROW((void)open_log(dir_ / "nowhere"), InputError);
}

TEST_F(SourceRegistry, WhatIsNoInputIsRefusedWithTheKindsItCouldBe) {
  fs::create_directories(dir_ / "photos");
  const std::string folder = refusal(dir_ / "photos");
  const std::string text = refusal(file("notes.txt", "a text file\n"));
  for (const std::string& message : {folder, text}) {
    EXPECT_NE(message.find(" is not a log ("), std::string::npos) << message;
    for (const InputKindInfo& k : input_kinds()) EXPECT_NE(message.find(k.what), std::string::npos) << message;
  }
  EXPECT_NE(folder.find("photos is not a log (a folder with neither"), std::string::npos) << folder;
  EXPECT_NE(text.find("notes.txt is not a log (a file that is neither"), std::string::npos) << text;
}

TEST_F(SourceRegistry, FoldersAreToldByTheirFiles) {
  const test::KittiFixture kitti;
  EXPECT_EQ(identify_input(kitti.drive()), InputKind::kKittiRaw);
  // A recording folder: profile.toml and link.pcap, whatever else it has.
  fs::create_directories(dir_ / "rec" / "velodyne_points");
  std::ofstream(dir_ / "rec" / "profile.toml") << "";
  std::ofstream(dir_ / "rec" / "link.pcap") << "";
  EXPECT_EQ(identify_input(dir_ / "rec"), InputKind::kLinkRecording);
  // One of the two KITTI folders is enough to be read as a drive (its reader says what is missing).
  fs::create_directories(dir_ / "oxts-only" / "oxts");
  EXPECT_EQ(identify_input(dir_ / "oxts-only"), InputKind::kKittiRaw);
}

TEST_F(SourceRegistry, FilesAreToldByTheirBytesBeforeTheirNames) {
  // A capture and a map under names that say nothing, or the wrong thing.
  const fs::path pcap = capture("drive.bin");
  EXPECT_EQ(identify_input(pcap), InputKind::kVelodyneCapture);
  { MapStore(dir_ / "map.pcap", MapOpen::kWrite).begin_session("registry test"); }
  EXPECT_EQ(identify_input(dir_ / "map.pcap"), InputKind::kMap);
  // Bytes that are neither: the name decides, and the reader reports what is wrong.
  EXPECT_EQ(identify_input(file("junk.PCAP", "not a capture")), InputKind::kVelodyneCapture);
  EXPECT_EQ(identify_input(file("empty.terrain", "")), InputKind::kMap);
  EXPECT_EQ(identify_input(file("cut.pcapng", "\x0a\x0d")), InputKind::kVelodyneCapture);
  EXPECT_THROW((void)open_log(dir_ / "junk.PCAP"), IoError);
}

TEST_F(SourceRegistry, EachLogOpensAsItsOwnReaderOpensIt) {
  const test::KittiFixture kitti(4);
  const auto by_registry = open_log(kitti.drive(), SourceOptions{.load_images = false});
  KittiRawReader by_hand(kitti.drive(), KittiReaderOptions{.load_images = false});
  EXPECT_NE(dynamic_cast<KittiRawReader*>(by_registry.get()), nullptr);
  EXPECT_EQ(by_registry->size(), by_hand.size());
  EXPECT_EQ(by_registry->stamp_ns(3), by_hand.stamp_ns(3));

  const fs::path pcap = capture("sim.pcap");
  double progress = 0.0;
  const auto capture_source = open_log(pcap, SourceOptions{.on_progress = [&](double f) { progress = f; }});
  VelodynePcapSource capture_by_hand(pcap);
  EXPECT_NE(dynamic_cast<VelodynePcapSource*>(capture_source.get()), nullptr);
  EXPECT_EQ(capture_source->size(), capture_by_hand.size());
  EXPECT_GE(capture_source->size(), 2U);
  EXPECT_EQ(capture_source->read(1).lidar.points.size(), capture_by_hand.read(1).lidar.points.size());
  EXPECT_EQ(progress, 1.0);
}

TEST_F(SourceRegistry, AMapIsNoLog) {
  { MapStore(dir_ / "drive.terrain", MapOpen::kWrite).begin_session("registry test"); }
  try {
    (void)open_log(dir_ / "drive.terrain");
    ADD_FAILURE() << "a map opened as a log";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("drive.terrain: a map file, not a log"), std::string::npos) << e.what();
  }
}

TEST_F(SourceRegistry, TheKindsAreListedInOrderAsOnePhrase) {
  EXPECT_EQ(accepted_inputs(),
            "a KITTI raw drive folder (velodyne_points/ and oxts/; a simulator recording is one), a robot link "
            "recording folder (profile.toml and link.pcap), a Velodyne capture (.pcap or .pcapng), or a map file "
            "(.terrain)");
  EXPECT_EQ(accepted_logs(),
            "a KITTI raw drive folder (velodyne_points/ and oxts/; a simulator recording is one), a robot link "
            "recording folder (profile.toml and link.pcap), or a Velodyne capture (.pcap or .pcapng)");
  for (const InputKindInfo& k : input_kinds()) EXPECT_EQ(&input_kind_info(k.kind), &k);
}

}  // namespace
}  // namespace terrascope
