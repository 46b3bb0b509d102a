#pragma once
// The telemetry dock: time, position (geodetic and ENU), speed, heading, attitude, fix quality,
// batch rate, per-stage pipeline times, resident memory and rejected or dropped data.

#include <cstdint>
#include <map>
#include <optional>

#include <QString>
#include <QWidget>

#include "core/geometry/nav_sample.hpp"
#include "core/pipeline/terrain_pipeline.hpp"

class QLabel;
class QFormLayout;

namespace terrascope::ui {

class TelemetryPanel : public QWidget {
  Q_OBJECT

 public:
  explicit TelemetryPanel(QWidget* parent = nullptr);

  void show_time(std::int64_t t_ns, std::int64_t begin_ns);
  // `track_speed_mps`: the speed along the trajectory, shown when the fix reports no velocity.
  void show_nav(const NavSample& nav, std::optional<double> track_speed_mps = std::nullopt);
  void show_nav_missing();
  void show_pose(const Eigen::Isometry3d& T_world_lidar);
  void show_report(const BatchReport& report, double batch_rate_hz);
  void show_past_batch(std::int64_t map_batch);  // a scrubbed view: no live stage times
  void show_counts(std::size_t voxels_total, std::size_t rejected_batches, std::size_t dropped_batches);
  void show_memory(double resident_mb);

  QString value(const QString& field) const;  // the text shown for a field (tests, screenshots)

 private:
  void set(const QString& field, const QString& text);

  QFormLayout* form_ = nullptr;
  std::map<QString, QLabel*> values_;
};

}  // namespace terrascope::ui
