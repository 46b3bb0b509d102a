// Ground segmentation accuracy against the simulator's per-point labels on the fixed 60 s
// drives (sim/drives.hpp), the same runs as `terrascope-cli eval-ground` and the README.
// Thresholds sit a little below what was measured (README), so a regression fails.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/eval/ground_eval.hpp"
#include "sim/drives.hpp"

namespace terrascope {
namespace {

std::vector<GroundScores> evaluate(const std::string& drive) {
  sim::SimConfig config = *sim::standard_drive(drive, 1, 60.0);
  config.render_cameras = false;
  sim::SimSource source(config);
  std::vector<GroundSegmentationConfig> methods(2);
  methods[0].method = GroundMethod::kGlobalHistogram;
  methods[1].method = GroundMethod::kLocalHistogram;
  return evaluate_ground(
      source, [&](std::size_t) { return std::optional(source.truth().labels); }, RegistrationConfig{}, methods);
}

TEST(GroundAccuracy, DefaultDrive) {
  const std::vector<GroundScores> s = evaluate("default");
  // Measured at seed 1: paper 82.98 / 94.89 / 88.54, local 93.19 / 99.95 / 96.45 (positions and
  // tilt fitted by a quadratic over ±0.5 s). Better poses score a little lower with fewer
  // errors — the ground layer thins, the wall-base false ground stays: without the tilt fit
  // 93.45 / 99.95 / 96.59 (146,686 false ground voxels, not 145,218; 2.09 M true ground, not
  // 1.99 M); with a linear ±0.1 s fit of positions only 93.59 / 99.95 / 96.66; unsmoothed
  // 94.06 / 99.95 / 96.91 over 4.04 M voxels.
  EXPECT_EQ(s[1].unlabeled, 0U);
  EXPECT_GT(s[1].precision(), 93.0);
  EXPECT_GT(s[1].recall(), 99.8);
  EXPECT_GT(s[1].f1(), 96.3);
  EXPECT_GT(s[0].f1(), 88.3);
  EXPECT_GT(s[1].f1(), s[0].f1() + 5.0);
}

TEST(GroundAccuracy, HillyDrive) {
  const std::vector<GroundScores> s = evaluate("hilly");
  // Measured at seed 1: paper 75.73 / 92.94 / 83.46, local 93.77 / 99.71 / 96.65 (positions and
  // tilt, quadratic ±0.5 s; without the tilt fit 93.92 / 99.79 / 96.77; linear ±0.1 s fit of
  // positions only 94.02 / 99.77 / 96.81; unsmoothed 94.53 / 99.75 / 97.07).
  EXPECT_GT(s[1].precision(), 93.5);
  EXPECT_GT(s[1].recall(), 99.5);
  EXPECT_GT(s[1].f1(), 96.5);
  EXPECT_GT(s[0].f1(), 83.2);
  EXPECT_GT(s[1].f1(), s[0].f1() + 8.0);
}

}  // namespace
}  // namespace terrascope
