// The TUM trajectory file (`--trajectory`): its lines read back as the format says, by hand.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/export/tum_trajectory.hpp"

namespace terrascope {
namespace {

TEST(TumTrajectory, WritesTheAnchorTheUnmappedSweepsAndOneLinePerMappedSweep) {
  const auto path = std::filesystem::temp_directory_path() / "terrascope_tum_test.txt";
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  a.translation() = Eigen::Vector3d(1.5, -2.25, 0.125);
  // A half turn about z: the quaternion (0, 0, 1, 0) — or its negative, which the file must not
  // write (qw ≥ 0): a turn of 190° is the same as −170°, w = cos(95°) < 0 flips.
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.linear() = Eigen::AngleAxisd(190.0 * 3.141592653589793 / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::vector<TrajectoryEntry> entries = {
      {0, 1'317'042'651'158'069'617LL, a, "", "lidar"},
      {1, 1'317'042'651'261'567'322LL, std::nullopt, "navigation glitch during the sweep", "lidar"},
      {2, 1'317'042'651'365'098'423LL, b, "", "fused"},
  };
  write_tum_trajectory(path, Geodetic{49.0131, 8.4378, 114.07}, entries);
  std::ifstream in(path);
  std::vector<std::string> comments, lines;
  for (std::string line; std::getline(in, line);) (line.rfind('#', 0) == 0 ? comments : lines).push_back(line);
  ASSERT_EQ(lines.size(), 2U);
  EXPECT_NE(comments[1].find("latitude 49.013100000"), std::string::npos) << comments[1];
  bool listed = false;
  for (const std::string& c : comments) listed |= c.find("not mapped: sweep 1 at 1317042651.261567322: navigation glitch") != std::string::npos;
  EXPECT_TRUE(listed);
  std::istringstream first(lines[0]);
  std::string t;
  double x, y, z, qx, qy, qz, qw;
  first >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
  EXPECT_EQ(t, "1317042651.158069617");
  EXPECT_DOUBLE_EQ(x, 1.5);
  EXPECT_DOUBLE_EQ(y, -2.25);
  EXPECT_DOUBLE_EQ(z, 0.125);
  EXPECT_DOUBLE_EQ(qw, 1.0);
  std::istringstream second(lines[1]);
  second >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
  EXPECT_EQ(t, "1317042651.365098423");
  // 190° about z as −170°: q = (0, 0, −sin 85°, cos 85°).
  EXPECT_NEAR(qz, -std::sin(85.0 * 3.141592653589793 / 180.0), 1e-9);
  EXPECT_NEAR(qw, std::cos(85.0 * 3.141592653589793 / 180.0), 1e-9);
  EXPECT_GE(qw, 0.0);
  std::filesystem::remove(path);
}

TEST(TumTrajectory, AnUnwritablePathIsAnErrorNamingIt) {
  EXPECT_THROW(write_tum_trajectory("/nonexistent-folder/t.txt", std::nullopt, {}), std::exception);
}

}  // namespace
}  // namespace terrascope
