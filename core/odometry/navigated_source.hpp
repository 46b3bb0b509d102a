#pragma once
// A source whose batches are placed by the odometry (`--navigation lidar|fused|auto`): it wraps
// any BatchSource — a log, the simulator, the live link — and hands on its batches with their
// navigation replaced by OdometryNavigator's (docs/odometry.md). The odometry runs once, in
// batch order; the poses it gave each batch are kept (three samples a batch), so that a batch
// read again later (a playback scrubbed back) comes with the same poses, and one read ahead is
// reached by running the odometry through the batches before it.
//
// `auto` resolves on the first batch from what its navigation measures (navigation_mode.hpp):
// an INS at ≥ 10 Hz passes every batch through untouched. An explicit `ins` or `fused` whose
// source lacks that navigation throws ConfigError, naming what is missing, on the first batch.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/odometry/odometry_navigator.hpp"
#include "core/sensors/batch_source.hpp"

namespace terrascope::odometry {

class NavigatedSource final : public BatchSource {
 public:
  NavigatedSource(BatchSource& inner, NavigationMode mode, const NavigatorConfig& config = {});

  std::string name() const override { return inner_.name(); }
  std::size_t size() const override { return inner_.size(); }
  std::int64_t stamp_ns(std::size_t i) const override { return inner_.stamp_ns(i); }
  SensorBatch read(std::size_t i) override;
  std::optional<SensorBatch> next(std::size_t i) override;
  void interrupt() override { inner_.interrupt(); }
  std::shared_ptr<const RigCalibration> rig() const override { return inner_.rig(); }
  const Diagnostics& diagnostics() const override { return inner_.diagnostics(); }

  // For a log (all its batches there): reads its first batch and says what the requested mode
  // lacks ("" when nothing), before any work — so a command can refuse at once (exit 2).
  std::string missing_navigation();

  // The mode the first batch resolved `auto` to (the requested one before any batch).
  NavigationMode mode() const { return resolved_.value_or(requested_); }
  NavigatorCounts counts() const { return navigator_ ? navigator_->counts() : NavigatorCounts{}; }
  FusionCounts fusion_counts() const { return navigator_ ? navigator_->fusion_counts() : FusionCounts{}; }
  // The odometry's world frame (its anchor), once the first batch has set it.
  std::optional<LocalTangentPlane> world() const { return navigator_ ? navigator_->world() : std::nullopt; }
  // What the odometry did, as lines for a command's summary ("" while it has not run).
  std::string summary() const;

 private:
  // The mode `first` resolves the requested one to; `missing` what it lacks ("" when nothing).
  NavigationMode resolve_for(const SensorBatch& first, std::string& missing) const;
  void resolve(const SensorBatch& first);
  static bool has_fix(const SensorBatch& b);
  std::optional<NavSample> first_fix_ahead();
  void degrade(SensorBatch& batch);  // --gnss-from-ins
  // Places batch i (the next one the odometry has not seen) or, for one placed before, restores
  // its poses.
  void place(SensorBatch& batch, std::size_t i);

  BatchSource& inner_;
  NavigationMode requested_;
  std::optional<NavigationMode> resolved_;
  NavigatorConfig config_;
  std::optional<OdometryNavigator> navigator_;  // once resolved to lidar or fused
  struct Kept {
    std::vector<NavSample> nav;
    SweepPlacement placement;
  };
  std::vector<Kept> kept_;  // by batch index
  std::int64_t ins_period_ns_ = 0;  // the INS's sample spacing, for --gnss-from-ins
};

}  // namespace terrascope::odometry
