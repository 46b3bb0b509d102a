// What a run writes: the PLY file and the summary.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/base/error.hpp"
#include "core/export/ply_writer.hpp"
#include "core/pipeline/run_summary.hpp"

namespace terrascope {
namespace {

TEST(PlyWriter, WritesAHeaderAndLittleEndianFloatRecords) {
  const auto path = std::filesystem::temp_directory_path() / "terrascope_test_voxels.ply";
  std::vector<NewVoxel> voxels(2);
  voxels[0] = {{1, 2, 3}, 0.15F, 0.25F, 0.35F, 0.5F, 7};
  voxels[1] = {{-1, 0, 0}, -0.05F, 0.0F, 0.01F, 1.0F, 8};
  write_voxels_ply(path, voxels);

  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment terrascope registered voxels, ENU metres\n"
      "element vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\n"
      "end_header\n";
  ASSERT_EQ(bytes.size(), header.size() + 2 * 16);
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  float rec[8];
  std::memcpy(rec, bytes.data() + header.size(), sizeof rec);
  EXPECT_EQ(rec[0], 0.15F);
  EXPECT_EQ(rec[3], 0.5F);
  EXPECT_EQ(rec[4], -0.05F);
  EXPECT_EQ(rec[7], 1.0F);
  std::filesystem::remove(path);
}

TEST(PlyWriter, UnwritablePathIsAnIoErrorNamingIt) {
  try {
    write_voxels_ply("/nonexistent-dir/x.ply", {});
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.ply"), std::string::npos);
  }
}

BatchRegistration batch(std::size_t index, std::size_t points, std::uint64_t fresh, std::uint64_t redundant,
                        double ms) {
  BatchRegistration r;
  r.index = index;
  r.stamp_ns = static_cast<std::int64_t>(index) * 100'000'000;
  r.points_sensed = points;
  r.counters.new_voxels = fresh;
  r.counters.redundant = redundant;
  r.counters.points_outside = points - fresh - redundant;
  r.elapsed_ms = ms;
  return r;
}

TEST(RunSummary, TotalsMedianAndRedundancy) {
  RunSummary s;
  s.add(batch(0, 100, 90, 10, 3.0), 0);
  s.add(batch(1, 100, 20, 78, 1.0), 0);
  s.add(batch(2, 100, 10, 90, 2.0), 0);
  EXPECT_EQ(s.frames, 3u);
  EXPECT_EQ(s.points_sensed, 300u);
  EXPECT_EQ(s.voxels_registered, 120u);
  EXPECT_EQ(s.points_outside_window, 2u);
  // 178 redundant of the 298 points inside the window.
  EXPECT_DOUBLE_EQ(s.redundant_fraction(), 178.0 / 298.0);
  EXPECT_DOUBLE_EQ(s.registration_ms_median(), 2.0);
  s.add(batch(3, 100, 0, 100, 10.0), 0);
  EXPECT_DOUBLE_EQ(s.registration_ms_median(), 2.5);  // (2 + 3) / 2
  EXPECT_DOUBLE_EQ(s.duration_s(), 0.3);

  const auto j = nlohmann::json::parse(s.to_json());
  for (const char* key : {"frames", "points_sensed", "voxels_registered", "redundant_fraction",
                          "registration_ms_median", "batches"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["batches"].size(), 4u);
  EXPECT_EQ(j["batches"][1]["new_voxels"], 20);
}

}  // namespace
}  // namespace terrascope
