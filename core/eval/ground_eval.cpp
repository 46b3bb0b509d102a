#include "core/eval/ground_eval.hpp"

#include <memory>
#include <utility>

#include "core/base/median.hpp"

namespace terrascope {

bool is_ground_label(std::uint16_t label) {
  switch (label) {
    case 40:  // road
    case 44:  // parking
    case 48:  // sidewalk
    case 49:  // other-ground
    case 60:  // lane marking
    case 72:  // terrain
      return true;
    default:
      return false;
  }
}

double GroundScores::precision() const {
  const std::size_t predicted = true_ground + false_ground;
  return predicted == 0 ? 0.0 : 100.0 * static_cast<double>(true_ground) / static_cast<double>(predicted);
}

double GroundScores::recall() const {
  const std::size_t actual = true_ground + missed_ground;
  return actual == 0 ? 0.0 : 100.0 * static_cast<double>(true_ground) / static_cast<double>(actual);
}

double GroundScores::f1() const {
  const double p = precision(), r = recall();
  return p + r == 0.0 ? 0.0 : 2.0 * p * r / (p + r);
}

void GroundScores::add(const GroundScores& o) {
  true_ground += o.true_ground;
  false_ground += o.false_ground;
  missed_ground += o.missed_ground;
  true_nonground += o.true_nonground;
  unlabeled += o.unlabeled;
  batches += o.batches;
}

std::vector<GroundScores> evaluate_ground(BatchSource& source, const LabelSource& labels,
                                          const RegistrationConfig& registration,
                                          std::span<const GroundSegmentationConfig> segmentations) {
  Registration reg(registration);
  std::vector<std::unique_ptr<TerrainBuilder>> builders;  // not movable (threads, an Embree scene)
  for (const GroundSegmentationConfig& s : segmentations) {
    TerrainConfig terrain;
    terrain.segmentation = s;
    terrain.color = false;
    terrain.texture_jobs = false;
    builders.push_back(std::make_unique<TerrainBuilder>(terrain));
  }
  std::vector<GroundScores> scores(segmentations.size());
  std::vector<std::vector<double>> ms(segmentations.size());
  std::vector<VoxelClass> classes;
  for (std::size_t i = 0; i < source.size(); ++i) {
    const SensorBatch batch = source.read(i);
    const BatchRegistration r = reg.process(batch);
    const auto truth = r.voxels.empty() ? std::nullopt : labels(i);
    for (std::size_t m = 0; m < builders.size(); ++m) {
      const TerrainBatchStats stats = builders[m]->add(batch, r, reg.trajectory(), nullptr, &classes);
      GroundScores& sc = scores[m];
      ++sc.batches;
      if (r.voxels.empty()) continue;
      ms[m].push_back(stats.segmentation_ms);
      for (std::size_t j = 0; j < r.voxels.size(); ++j) {
        const std::uint32_t p = r.voxels[j].point_index;
        if (!truth || p >= truth->size()) {
          ++sc.unlabeled;
          continue;
        }
        const bool ground = is_ground_label((*truth)[p]);
        const bool said_ground = classes[j] == VoxelClass::kGround;
        if (ground && said_ground) ++sc.true_ground;
        if (ground && !said_ground) ++sc.missed_ground, ++sc.missed_ground_by_label[(*truth)[p]];
        if (!ground && said_ground) ++sc.false_ground, ++sc.false_ground_by_label[(*truth)[p]];
        if (!ground && !said_ground) ++sc.true_nonground;
      }
    }
  }
  for (std::size_t m = 0; m < scores.size(); ++m) scores[m].segmentation_ms_median = median(std::move(ms[m]));
  return scores;
}

}  // namespace terrascope
