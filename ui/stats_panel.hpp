#pragma once
// The statistics dock (Qt Charts): for the operator's own drive, points sensed against voxels
// registered per batch and in total (the paper's Figure 9), the time of each pipeline stage per
// batch, and the TDB's size against the raw image bytes that painted it (Figure 14).

#include <cstdint>

#include <QWidget>

#include "core/pipeline/terrain_pipeline.hpp"

class QChart;
class QLineSeries;
class QValueAxis;
class QTabWidget;

namespace terrascope::ui {

class StatsPanel : public QWidget {
  Q_OBJECT

 public:
  explicit StatsPanel(QWidget* parent = nullptr);

  void clear();
  // One batch: `t_s` its time into the log, `image_bytes` the raw bytes of its images.
  void add(const BatchReport& report, double t_s, std::size_t image_bytes);
  std::size_t samples() const { return samples_; }

 private:
  struct Plot {
    QChart* chart = nullptr;
    QValueAxis* x = nullptr;
    QValueAxis* y = nullptr;
    std::vector<QLineSeries*> series;
    double y_max = 1.0;
  };
  Plot make_plot(const QString& title, const QString& y_title, const std::vector<QString>& names);
  void append(Plot& plot, std::size_t series, double x, double y);

  QTabWidget* tabs_ = nullptr;
  Plot per_batch_, totals_, stages_, tdb_;
  double points_total_ = 0.0, voxels_total_ = 0.0, image_mb_ = 0.0, x_max_ = 1.0;
  std::size_t samples_ = 0;
};

}  // namespace terrascope::ui
