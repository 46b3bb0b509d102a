#pragma once
// The camera dock: a thumbnail of every camera's image for the current time; a click opens the
// image at full size. A map file opened alone has no images, and the dock says so.

#include <vector>

#include <QImage>
#include <QWidget>

#include "core/sensors/sensor_batch.hpp"

class QLabel;
class QHBoxLayout;

namespace terrascope::ui {

class CameraPanel : public QWidget {
  Q_OBJECT

 public:
  explicit CameraPanel(QWidget* parent = nullptr);

  void set_cameras(const std::vector<QString>& names);  // one thumbnail each
  void show_images(const std::vector<CameraImage>& images);
  void show_message(const QString& text);  // instead of thumbnails

  std::size_t thumbnails() const { return thumbs_.size(); }
  QWidget* thumbnail(std::size_t camera) const;  // click it to enlarge
  QImage image(std::size_t camera) const;  // the last image shown (empty if none)
  QString message() const;

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  void enlarge(std::size_t camera);

  QHBoxLayout* row_ = nullptr;
  QLabel* message_ = nullptr;
  std::vector<QLabel*> thumbs_;
  std::vector<QImage> images_;
  std::vector<QString> names_;
};

// BGR 8-bit → a deep-copied QImage.
QImage to_qimage(const cv::Mat& bgr);

}  // namespace terrascope::ui
