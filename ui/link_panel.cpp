#include "ui/link_panel.hpp"

#include <chrono>
#include <cmath>

#include <QDateTime>
#include <QGridLayout>
#include <QStandardPaths>
#include <QLabel>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>

#include "core/base/timestamp.hpp"
#include "core/link/link_recording.hpp"
#include "ui/robot_connection.hpp"

namespace terrascope::ui {
namespace {

QString stream_row(const char* name, const StreamHealth& s, std::int64_t now_ns) {
  const QString seen = s.last_seen_ns == 0 ? QStringLiteral("never")
                                           : QStringLiteral("%1 s ago").arg(static_cast<double>(now_ns - s.last_seen_ns) * 1e-9, 0, 'f', 1);
  const QString latency = std::isfinite(s.latency_ms) ? QStringLiteral("%1 ms").arg(s.latency_ms, 0, 'f', 0) : QStringLiteral("–");
  return QStringLiteral("<tr><td><b>%1</b></td><td align=right>%2/s</td><td align=right>%3 %</td><td align=right>%4</td>"
                        "<td align=right>%5</td><td>%6</td></tr>")
      .arg(QString::fromLatin1(name))
      .arg(s.rate_hz, 0, 'f', 0)
      .arg(100.0 * s.loss_fraction(), 0, 'f', 1)
      .arg(s.rejected)
      .arg(latency, seen);
}

}  // namespace

LinkPanel::LinkPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  streams_ = new QLabel(tr("Not connected to a robot"), this);
  streams_->setTextFormat(Qt::RichText);
  layout->addWidget(streams_);
  commands_ = new QLabel(this);
  commands_->setWordWrap(true);
  layout->addWidget(commands_);
  auto* pad = new QGridLayout();
  auto button = [&](const QString& label, int key, int row, int column) {
    auto* b = new QPushButton(label, this);
    b->setAutoRepeat(false);
    b->setFocusPolicy(Qt::NoFocus);
    connect(b, &QPushButton::pressed, this, [this, key] { hold(key, true); });
    connect(b, &QPushButton::released, this, [this, key] { hold(key, false); });
    pad->addWidget(b, row, column);
  };
  button(tr("▲ W"), Qt::Key_W, 0, 1);
  button(tr("◀ A"), Qt::Key_A, 1, 0);
  button(tr("▼ S"), Qt::Key_S, 1, 1);
  button(tr("D ▶"), Qt::Key_D, 1, 2);
  layout->addLayout(pad);
  estop_ = new QPushButton(tr("EMERGENCY STOP (Esc)"), this);
  estop_->setCheckable(true);
  estop_->setFocusPolicy(Qt::NoFocus);
  estop_->setStyleSheet(QStringLiteral("QPushButton { background: #b3261e; color: white; font-weight: bold; padding: 8px; }"
                                       "QPushButton:checked { background: #601410; }"
                                       "QPushButton:disabled { background: #d9b3b0; color: #f5f5f5; }"));
  connect(estop_, &QPushButton::toggled, this, [this](bool on) {
    if (on) {
      estop_since_ns_ = wall_clock_ns();
    }
    if (connection_ && connection_->commands()) connection_->commands()->set_emergency_stop(on);
    estop_->setText(on ? tr("STOPPED — click to release") : tr("EMERGENCY STOP (Esc)"));
    refresh();
  });
  layout->addWidget(estop_);
  record_ = new QPushButton(tr("● Record"), this);
  record_->setCheckable(true);
  record_->setFocusPolicy(Qt::NoFocus);
  record_->setToolTip(tr("Record everything the link receives (profile, LiDAR pcap, navigation, camera frames)"));
  connect(record_, &QPushButton::clicked, this, [this](bool on) {
    if (!on) {
      stop_recording();
      return;
    }
    const QString folder = QStandardPaths::writableLocation(QStandardPaths::AppDataLocation) +
                           QStringLiteral("/recordings/live-") +
                           QDateTime::currentDateTime().toString(QStringLiteral("yyyyMMdd-HHmmss"));
    start_recording(folder);
  });
  layout->addWidget(record_);
  record_label_ = new QLabel(this);
  record_label_->setWordWrap(true);
  record_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(record_label_);
  layout->addStretch(1);
  timer_ = new QTimer(this);
  connect(timer_, &QTimer::timeout, this, &LinkPanel::refresh);
  timer_->start(250);
  heartbeat_ = new QTimer(this);
  connect(heartbeat_, &QTimer::timeout, this, [this] {
    if (connection_ && connection_->commands()) connection_->commands()->heartbeat();
  });
  heartbeat_->start(50);
  set_connection(nullptr);
}

bool LinkPanel::start_recording(const QString& folder) {
  if (!connection_) return false;
  try {
    recorder_ = std::make_shared<LinkRecorder>(folder.toStdString(), connection_->link()->profile());
  } catch (const std::exception& e) {
    record_label_->setText(tr("Cannot record: %1").arg(QString::fromStdString(e.what())));
    record_->setChecked(false);
    return false;
  }
  connection_->link()->record_to(recorder_);
  record_->setChecked(true);
  record_label_->setText(tr("Recording to %1").arg(folder));
  return true;
}

void LinkPanel::stop_recording() {
  if (!recorder_) return;
  if (connection_) connection_->link()->record_to(nullptr);
  const QString folder = QString::fromStdString(recorder_->folder().string());
  try {
    recorder_->close();
    record_label_->setText(tr("Recorded %1 datagrams and %2 frames to %3 (File > Open log plays it)")
                               .arg(recorder_->datagrams())
                               .arg(recorder_->frames())
                               .arg(folder));
  } catch (const std::exception& e) {
    record_label_->setText(tr("The recording in %1 is incomplete: %2").arg(folder, QString::fromStdString(e.what())));
  }
  recorder_.reset();
  record_->setChecked(false);
}

void LinkPanel::set_connection(RobotConnection* connection) {
  stop_recording();
  connection_ = connection;
  held_.clear();
  estop_->setChecked(false);
  const bool drivable = connection_ && connection_->commands();
  estop_->setEnabled(drivable);
  for (QPushButton* b : findChildren<QPushButton*>()) b->setEnabled(drivable);
  record_->setEnabled(connection_ != nullptr);
  refresh();
}

bool LinkPanel::is_drive_key(int key) {
  static const std::set<int> keys = {Qt::Key_W,  Qt::Key_A,    Qt::Key_S,    Qt::Key_D,     Qt::Key_Up,
                                     Qt::Key_Left, Qt::Key_Down, Qt::Key_Right, Qt::Key_Escape};
  return keys.contains(key);
}

bool LinkPanel::drive_key(int key, bool down) {
  if (!connection_ || !connection_->commands() || !is_drive_key(key)) return false;
  if (key == Qt::Key_Escape) {
    if (down) set_emergency_stop(true);
    return true;
  }
  const int as_letter = key == Qt::Key_Up ? Qt::Key_W : key == Qt::Key_Left ? Qt::Key_A
                        : key == Qt::Key_Down ? Qt::Key_S : key == Qt::Key_Right ? Qt::Key_D : key;
  hold(as_letter, down);
  return true;
}

void LinkPanel::set_emergency_stop(bool on) { estop_->setChecked(on); }

// The stop goes at 20 Hz until released; the robot's status says when it took it.
QString LinkPanel::estop_state(std::int64_t now) const {
  const auto status = connection_->link()->robot_status();
  if (status && status->first.emergency_stopped && status->second >= estop_since_ns_) {
    return tr(" — EMERGENCY STOP, acknowledged by the robot");
  }
  return tr(" — EMERGENCY STOP sent %1 s ago, not yet acknowledged by the robot")
      .arg(static_cast<double>(now - estop_since_ns_) * 1e-9, 0, 'f', 1);
}

void LinkPanel::release_drive_keys() {
  if (held_.empty()) return;
  held_.clear();
  send_held();
}

bool LinkPanel::emergency_stop() const { return estop_->isChecked(); }

void LinkPanel::hold(int key, bool down) {
  if (down) {
    held_.insert(key);
  } else {
    held_.erase(key);
  }
  send_held();
}

void LinkPanel::send_held() {
  if (!connection_ || !connection_->commands()) return;
  const float v = (held_.contains(Qt::Key_W) ? kDriveSpeedMps : 0.0F) - (held_.contains(Qt::Key_S) ? kDriveSpeedMps : 0.0F);
  const float w = (held_.contains(Qt::Key_A) ? kTurnRateRadps : 0.0F) - (held_.contains(Qt::Key_D) ? kTurnRateRadps : 0.0F);
  connection_->commands()->set(v, w);
}

QString LinkPanel::text() const { return streams_->text() + QStringLiteral("\n") + commands_->text(); }

void LinkPanel::refresh() {
  if (!connection_) {
    streams_->setText(tr("Not connected to a robot. File > Connect to robot…"));
    commands_->clear();
    return;
  }
  const LinkHealth h = connection_->link()->health();
  const std::int64_t now = wall_clock_ns();
  QString html = tr("<b>%1</b> — stream %2 (%3 connections)%4<br>")
                     .arg(QString::fromStdString(connection_->description()),
                          h.stream_connected ? tr("<span style='color:#1b7f3b'>up</span>")
                                             : tr("<span style='color:#b3261e'>DOWN</span>"))
                     .arg(h.stream_connects)
                     .arg(h.profile_received ? QString() : tr(", no profile yet"));
  html += QStringLiteral("<table cellspacing=4><tr><th></th><th>rate</th><th>loss</th><th>refused</th><th>latency</th>"
                         "<th>last seen</th></tr>");
  html += stream_row("LiDAR", h.lidar, now) + stream_row("position", h.position, now) + stream_row("navigation", h.nav, now) +
          stream_row("cameras", h.camera, now);
  html += QStringLiteral("</table>");
  // What the link takes is the robot's only when its handshake proved the key (docs/link-security.md).
  const LinkTrust& t = h.trust;
  if (t.authenticated) {
    html += tr("<span style='color:#1b7f3b'>authenticated</span>: robot \"%1\", session %2")
                .arg(QString::fromStdString(t.robot).toHtmlEscaped())
                .arg(t.robot_epoch);
  } else {
    html += tr("<span style='color:#b3261e'>robot not authenticated</span>");
  }
  if (t.unauthenticated_sensor) html += tr("; <span style='color:#b3261e'>LiDAR: unauthenticated sensor</span>");
  html += QStringLiteral("<br>");
  if (t.refused() + t.handshakes_failed + t.images_dropped + t.thread_faults > 0) {
    html += tr("<span style='color:#b3261e'>refused: %1 forged, %2 replayed, %3 from other senders, %4 stale, %5 before "
               "the session, %6 too far ahead; %7 failed handshakes, %8 forged frames; %9 images over budget; %10 "
               "faults caught</span><br>")
                .arg(t.forged)
                .arg(t.replayed)
                .arg(t.foreign_sender)
                .arg(t.stale)
                .arg(t.before_session)
                .arg(t.too_far_ahead)
                .arg(t.handshakes_failed)
                .arg(t.frames_forged)
                .arg(t.images_dropped)
                .arg(t.thread_faults);
  }
  html += tr("batches %1 received, %2 dropped by the link; images late %3, too old %4")
              .arg(h.batches)
              .arg(h.batches_dropped)
              .arg(h.images_late)
              .arg(h.images_too_old);
  if (!h.stream_connected && !h.last_error.empty()) {
    html += QStringLiteral("<br><span style='color:#b3261e'>%1</span>").arg(QString::fromStdString(h.last_error).toHtmlEscaped());
  }
  streams_->setText(html);

  QString c;
  if (CommandSender* s = connection_->commands()) {
    const DriveCommand last = s->last();
    c = tr("Commands: %1 sent, now %2 m/s, %3 rad/s%4.")
            .arg(s->sent())
            .arg(static_cast<double>(last.linear_mps), 0, 'f', 1)
            .arg(static_cast<double>(last.angular_radps), 0, 'f', 2)
            .arg(s->emergency_stop() ? estop_state(now) : QString());
  } else {
    c = tr("No link key: a bare sensor, view only (the robot profile names the key file).");
  }
  // The robot's own word on the commands (its status frames): any robot that sends them.
  if (const auto status = connection_->link()->robot_status()) {
    const RobotStatus& r = status->first;
    c += tr(" Robot (%1 s ago): %2 accepted, %3 refused (forged %4, replayed %5, stale %6, out of order %7, "
            "malformed %8, other sessions %12); dead-man stops %9; %10 m/s%11.")
             .arg(static_cast<double>(now - status->second) * 1e-9, 0, 'f', 1)
             .arg(r.accepted)
             .arg(r.refused())
             .arg(r.forged)
             .arg(r.replayed)
             .arg(r.stale)
             .arg(r.out_of_order)
             .arg(r.malformed)
             .arg(r.dead_man_stops)
             .arg(static_cast<double>(r.speed_mps), 0, 'f', 1)
             .arg(r.emergency_stopped ? tr(", EMERGENCY STOPPED") : QString())
             .arg(r.other_session);
  } else {
    c += tr(" The robot sends no status: what it accepted is not known here.");
  }
  commands_->setText(c);
}

}  // namespace terrascope::ui
