#include "ui/stats_panel.hpp"

#include <algorithm>

#include <QChart>
#include <QChartView>
#include <QLineSeries>
#include <QTabWidget>
#include <QValueAxis>
#include <QVBoxLayout>

namespace terrascope::ui {

StatsPanel::StatsPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  tabs_ = new QTabWidget(this);
  layout->addWidget(tabs_);
  per_batch_ = make_plot(tr("Per batch"), tr("count"), {tr("points sensed"), tr("voxels registered")});
  totals_ = make_plot(tr("Totals"), tr("millions"), {tr("points sensed"), tr("voxels registered")});
  stages_ = make_plot(tr("Stage times"), tr("ms"), {tr("registration"), tr("terrain"), tr("texture"), tr("store")});
  tdb_ = make_plot(tr("TDB vs images"), tr("MB"), {tr("raw images"), tr("TDB in memory")});
}

StatsPanel::Plot StatsPanel::make_plot(const QString& title, const QString& y_title, const std::vector<QString>& names) {
  Plot plot;
  plot.chart = new QChart();
  plot.chart->legend()->setAlignment(Qt::AlignBottom);
  plot.chart->setMargins(QMargins(2, 2, 2, 2));
  plot.x = new QValueAxis();
  plot.x->setTitleText(tr("log time (s)"));
  plot.x->setLabelFormat(QStringLiteral("%.0f"));
  plot.y = new QValueAxis();
  plot.y->setTitleText(y_title);
  plot.chart->addAxis(plot.x, Qt::AlignBottom);
  plot.chart->addAxis(plot.y, Qt::AlignLeft);
  for (const QString& name : names) {
    auto* s = new QLineSeries();
    s->setName(name);
    plot.chart->addSeries(s);
    s->attachAxis(plot.x);
    s->attachAxis(plot.y);
    plot.series.push_back(s);
  }
  auto* view = new QChartView(plot.chart, tabs_);
  view->setRenderHint(QPainter::Antialiasing, false);
  tabs_->addTab(view, title);
  return plot;
}

void StatsPanel::append(Plot& plot, std::size_t series, double x, double y) {
  plot.series[series]->append(x, y);
  if (y > plot.y_max) {
    plot.y_max = y * 1.15;
    plot.y->setRange(0.0, plot.y_max);
  }
  plot.x->setRange(0.0, x_max_);
  plot.x->setLabelFormat(x_max_ < 10.0 ? QStringLiteral("%.1f") : QStringLiteral("%.0f"));
}

void StatsPanel::clear() {
  for (Plot* p : {&per_batch_, &totals_, &stages_, &tdb_}) {
    for (QLineSeries* s : p->series) s->clear();
    p->y_max = 1.0;
  }
  points_total_ = voxels_total_ = image_mb_ = 0.0;
  x_max_ = 1.0;
  samples_ = 0;
}

void StatsPanel::add(const BatchReport& r, double t_s, std::size_t image_bytes) {
  x_max_ = std::max(x_max_, t_s);
  const auto voxels = static_cast<double>(r.registration.counters.new_voxels);
  points_total_ += static_cast<double>(r.registration.points_sensed);
  voxels_total_ += voxels;
  image_mb_ += static_cast<double>(image_bytes) / 1e6;
  append(per_batch_, 0, t_s, static_cast<double>(r.registration.points_sensed));
  append(per_batch_, 1, t_s, voxels);
  append(totals_, 0, t_s, points_total_ / 1e6);
  append(totals_, 1, t_s, voxels_total_ / 1e6);
  const double terrain_ms = r.terrain.segmentation_ms + r.terrain.color_ms + r.terrain.pdb_ms + r.terrain.mdb_ms +
                            r.terrain.color_mesh_ms + r.terrain.occlusion_ms + r.terrain.visibility_ms;
  append(stages_, 0, t_s, r.registration.elapsed_ms);
  append(stages_, 1, t_s, terrain_ms);
  append(stages_, 2, t_s, r.texture.paint_ms);
  append(stages_, 3, t_s, r.store.write_ms);
  append(tdb_, 0, t_s, image_mb_);
  append(tdb_, 1, t_s, static_cast<double>(r.texture.tdb_textures) * 1.048576);  // 1 MiB of texels each
  ++samples_;
}

}  // namespace terrascope::ui
