#pragma once
// Ground segmentation scored against per-point ground truth (the simulator's labels, or the
// SemanticKITTI-style .label files a recording carries): a voxel's true class is the label of
// the point that opened it (its representative point).

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/sensors/batch_source.hpp"
#include "core/terrain/registration.hpp"
#include "core/terrain/terrain_builder.hpp"

namespace terrascope {

// SemanticKITTI classes that are ground: road, parking, sidewalk, other-ground, lane marking, terrain.
bool is_ground_label(std::uint16_t label);

struct GroundScores {
  std::size_t true_ground = 0;    // ground, classified ground
  std::size_t false_ground = 0;   // nonground classified ground
  std::size_t missed_ground = 0;  // ground classified nonground
  std::size_t true_nonground = 0;
  std::size_t unlabeled = 0;                                    // voxels whose batch had no labels
  std::map<std::uint16_t, std::size_t> false_ground_by_label;   // which nonground classes were called ground
  std::map<std::uint16_t, std::size_t> missed_ground_by_label;  // which ground classes were missed
  double segmentation_ms_median = 0.0;
  std::size_t batches = 0;

  double precision() const;  // of the ground class, in percent
  double recall() const;
  double f1() const;
  void add(const GroundScores& other);
};

// Labels of batch i's LiDAR points, read after the batch (empty when there are none).
using LabelSource = std::function<std::optional<std::vector<std::uint16_t>>(std::size_t batch_index)>;

// Runs registration once and, for each segmentation config, a terrain stage (without images)
// over the whole source; scores every voxel. One result per config.
std::vector<GroundScores> evaluate_ground(BatchSource& source, const LabelSource& labels,
                                          const RegistrationConfig& registration,
                                          std::span<const GroundSegmentationConfig> segmentations);

}  // namespace terrascope
