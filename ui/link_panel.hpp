#pragma once
// The link dock of a live session: the robot link's health, always in view — per stream its
// rate, loss, refusals, latency and when it was last heard; the stream connection; batches
// dropped — and the driving controls: hold W/A/S/D or the arrow keys (or the on-screen
// buttons) to drive; Esc or the red button is the emergency stop, which holds until the button
// releases it. Commands go at 20 Hz through the connection's CommandSender. Record writes what
// the link receives as a link recording, which playback opens like any log.

#include <cstdint>
#include <memory>
#include <set>

#include <QWidget>

class QLabel;
class QPushButton;
class QTimer;

namespace terrascope {
class LinkRecorder;
}

namespace terrascope::ui {

class RobotConnection;

class LinkPanel : public QWidget {
  Q_OBJECT

 public:
  explicit LinkPanel(QWidget* parent = nullptr);

  void set_connection(RobotConnection* connection);  // null: no live session
  // A drive key (Qt::Key_W/A/S/D, arrows) went down or up; false when it is not one, or there
  // is nothing to drive.
  bool drive_key(int key, bool down);
  static bool is_drive_key(int key);  // W/A/S/D, the arrows, Esc
  void set_emergency_stop(bool on);
  bool emergency_stop() const;
  // The window lost the keyboard: keys held may never come up, so nothing is held any more.
  void release_drive_keys();
  QString text() const;  // what the health labels show (tests, screenshots)
  // Records everything the link receives into `folder` (a link recording) until stopped; false,
  // with the reason shown, when it cannot be created.
  bool start_recording(const QString& folder);
  void stop_recording();
  bool recording() const { return recorder_ != nullptr; }

  static constexpr float kDriveSpeedMps = 2.0F;
  static constexpr float kTurnRateRadps = 0.6F;

 private:
  void refresh();
  QString estop_state(std::int64_t now_ns) const;
  void send_held();
  void hold(int key, bool down);

  RobotConnection* connection_ = nullptr;
  QLabel* streams_ = nullptr;
  QLabel* commands_ = nullptr;
  QPushButton* estop_ = nullptr;
  QPushButton* record_ = nullptr;
  QLabel* record_label_ = nullptr;
  std::shared_ptr<LinkRecorder> recorder_;
  QTimer* timer_ = nullptr;
  // Beats the command sender from the UI thread (every 50 ms): a frozen window sends no driving
  // command after 250 ms, and the robot's dead man stops it (kHeartbeatTimeoutNs).
  QTimer* heartbeat_ = nullptr;
  std::set<int> held_;
  std::int64_t estop_since_ns_ = 0;  // when the emergency stop was pressed (system clock)
};

}  // namespace terrascope::ui
