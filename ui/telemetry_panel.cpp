#include "ui/telemetry_panel.hpp"

#include <cmath>
#include <numbers>

#include <QFontDatabase>
#include <QFormLayout>
#include <QLabel>

namespace terrascope::ui {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

const char* fix_name(int mode) {
  switch (mode) {
    case 0: return "none";
    case 1: return "GPS";
    case 2: return "DGPS";
    case 3: return "RTK float";
    case 4: return "RTK fixed";
    case 5: return "RTK integer";
    default: return "other";
  }
}

}  // namespace

TelemetryPanel::TelemetryPanel(QWidget* parent) : QWidget(parent) {
  form_ = new QFormLayout(this);
  form_->setLabelAlignment(Qt::AlignRight);
  form_->setContentsMargins(8, 6, 8, 6);
  form_->setVerticalSpacing(2);
  const QFont mono = QFontDatabase::systemFont(QFontDatabase::FixedFont);
  for (const char* field : {"Time", "Batch", "Lat / lon", "Altitude", "ENU", "Speed", "Heading", "Roll / pitch / yaw",
                            "GPS fix", "Batch rate", "Packets", "Stages", "Texture", "Store", "Voxels", "Rejected / dropped",
                            "Memory"}) {
    auto* label = new QLabel(QStringLiteral("–"), this);
    label->setFont(mono);
    label->setTextInteractionFlags(Qt::TextSelectableByMouse);
    form_->addRow(tr(field), label);
    values_[QString::fromLatin1(field)] = label;
  }
}

void TelemetryPanel::set(const QString& field, const QString& text) {
  if (auto it = values_.find(field); it != values_.end()) it->second->setText(text);
}

QString TelemetryPanel::value(const QString& field) const {
  const auto it = values_.find(field);
  return it == values_.end() ? QString() : it->second->text();
}

void TelemetryPanel::show_time(std::int64_t t_ns, std::int64_t begin_ns) {
  set(QStringLiteral("Time"), QStringLiteral("%1 s").arg(static_cast<double>(t_ns - begin_ns) * 1e-9, 0, 'f', 2));
}

void TelemetryPanel::show_nav(const NavSample& n, std::optional<double> track_speed_mps) {
  set(QStringLiteral("Lat / lon"), QStringLiteral("%1°, %2°").arg(n.lat_deg, 0, 'f', 7).arg(n.lon_deg, 0, 'f', 7));
  set(QStringLiteral("Altitude"), QStringLiteral("%1 m").arg(n.alt_m, 0, 'f', 2));
  const bool reported = n.vel_north_mps != 0.0 || n.vel_east_mps != 0.0;
  if (reported || !track_speed_mps) {
    const double speed = std::hypot(n.vel_north_mps, n.vel_east_mps);
    set(QStringLiteral("Speed"), QStringLiteral("%1 m/s (%2 km/h)").arg(speed, 0, 'f', 2).arg(speed * 3.6, 0, 'f', 1));
  } else {
    set(QStringLiteral("Speed"), QStringLiteral("%1 m/s (%2 km/h, along the track)")
                                     .arg(*track_speed_mps, 0, 'f', 2)
                                     .arg(*track_speed_mps * 3.6, 0, 'f', 1));
  }
  // Heading as a compass bearing (0 = north, clockwise) from the OXTS yaw (0 = east, CCW),
  // rounded before it wraps so that 359.96° reads 0.0°.
  double heading = std::round((90.0 - n.yaw_rad * kDeg) * 10.0) / 10.0;
  heading = std::fmod(std::fmod(heading, 360.0) + 360.0, 360.0);
  set(QStringLiteral("Heading"), QStringLiteral("%1°").arg(heading, 0, 'f', 1));
  set(QStringLiteral("Roll / pitch / yaw"), QStringLiteral("%1° / %2° / %3°")
                                                .arg(n.roll_rad * kDeg, 0, 'f', 2)
                                                .arg(n.pitch_rad * kDeg, 0, 'f', 2)
                                                .arg(n.yaw_rad * kDeg, 0, 'f', 2));
  set(QStringLiteral("GPS fix"), QStringLiteral("%1, %2 satellites, ±%3 m")
                                     .arg(QString::fromLatin1(fix_name(n.position_mode)))
                                     .arg(n.num_satellites)
                                     .arg(n.pos_accuracy_m, 0, 'f', 2));
}

void TelemetryPanel::show_nav_missing() {
  for (const char* f : {"Lat / lon", "Altitude", "Speed", "Heading", "Roll / pitch / yaw", "GPS fix"}) {
    set(QString::fromLatin1(f), tr("no navigation data"));
  }
}

void TelemetryPanel::show_pose(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d p = T.translation();
  set(QStringLiteral("ENU"), QStringLiteral("%1, %2, %3 m").arg(p.x(), 0, 'f', 2).arg(p.y(), 0, 'f', 2).arg(p.z(), 0, 'f', 2));
}

void TelemetryPanel::show_report(const BatchReport& r, double batch_rate_hz) {
  set(QStringLiteral("Batch"), QStringLiteral("%1: %2 points, %3 new voxels")
                                   .arg(r.index)
                                   .arg(r.registration.points_sensed)
                                   .arg(static_cast<qulonglong>(r.registration.counters.new_voxels)));
  set(QStringLiteral("Batch rate"), QStringLiteral("%1 Hz").arg(batch_rate_hz, 0, 'f', 1));
  set(QStringLiteral("Packets"), r.source.packets == 0 ? tr("not from packets")
                                                : QStringLiteral("%1 in the batch, %2 /s").arg(r.source.packets).arg(
                                                      static_cast<double>(r.source.packets) * batch_rate_hz, 0, 'f', 0));
  const double terrain_ms = r.terrain.segmentation_ms + r.terrain.color_ms + r.terrain.pdb_ms + r.terrain.mdb_ms +
                            r.terrain.color_mesh_ms + r.terrain.occlusion_ms + r.terrain.visibility_ms;
  set(QStringLiteral("Stages"), QStringLiteral("read %1, reg %2, terrain %3 ms")
                                    .arg(r.source.read_ms, 0, 'f', 1)
                                    .arg(r.registration.elapsed_ms, 0, 'f', 1)
                                    .arg(terrain_ms, 0, 'f', 1));
  set(QStringLiteral("Texture"), QStringLiteral("%1 jobs, %2 ms, %3 textures")
                                     .arg(r.texture.jobs)
                                     .arg(r.texture.paint_ms, 0, 'f', 1)
                                     .arg(r.texture.tdb_textures));
  set(QStringLiteral("Store"), r.store.durable ? QStringLiteral("batch %1 durable, %2 ms, queue %3")
                                                     .arg(r.store.map_index)
                                                     .arg(r.store.write_ms, 0, 'f', 1)
                                                     .arg(r.store.queue_depth)
                                               : tr("not stored"));
}

void TelemetryPanel::show_past_batch(std::int64_t map_batch) {
  set(QStringLiteral("Batch"), tr("%1 (from the map)").arg(map_batch));
  for (const char* f : {"Batch rate", "Packets", "Stages", "Texture", "Store"}) set(QString::fromLatin1(f), QStringLiteral("–"));
}

void TelemetryPanel::show_counts(std::size_t voxels_total, std::size_t rejected, std::size_t dropped) {
  set(QStringLiteral("Voxels"), QString::number(voxels_total));
  set(QStringLiteral("Rejected / dropped"), QStringLiteral("%1 / %2 batches").arg(rejected).arg(dropped));
}

void TelemetryPanel::show_memory(double resident_mb) {
  set(QStringLiteral("Memory"), QStringLiteral("%1 MB resident").arg(resident_mb, 0, 'f', 0));
}

}  // namespace terrascope::ui
