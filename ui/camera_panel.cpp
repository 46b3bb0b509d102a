#include "ui/camera_panel.hpp"

#include <QDialog>
#include <QEvent>
#include <QHBoxLayout>
#include <QLabel>
#include <QMouseEvent>
#include <QVBoxLayout>

#include <opencv2/imgproc.hpp>

namespace terrascope::ui {

QImage to_qimage(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) return {};
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return QImage(rgb.data, rgb.cols, rgb.rows, static_cast<qsizetype>(rgb.step), QImage::Format_RGB888).copy();
}

CameraPanel::CameraPanel(QWidget* parent) : QWidget(parent) {
  auto* column = new QVBoxLayout(this);
  column->setContentsMargins(4, 4, 4, 4);
  message_ = new QLabel(tr("No log open"), this);
  message_->setAlignment(Qt::AlignCenter);
  column->addWidget(message_);
  row_ = new QHBoxLayout();
  column->addLayout(row_);
}

void CameraPanel::set_cameras(const std::vector<QString>& names) {
  for (QLabel* t : thumbs_) delete t;
  thumbs_.clear();
  names_ = names;
  images_.assign(names.size(), QImage());
  for (std::size_t i = 0; i < names.size(); ++i) {
    auto* thumb = new QLabel(this);
    thumb->setMinimumSize(160, 120);
    thumb->setAlignment(Qt::AlignCenter);
    thumb->setToolTip(tr("%1 — click to enlarge").arg(names[i]));
    thumb->setText(names[i]);
    thumb->setStyleSheet(QStringLiteral("QLabel { background: #202428; color: #9aa; }"));
    thumb->installEventFilter(this);
    row_->addWidget(thumb);
    thumbs_.push_back(thumb);
  }
  message_->setVisible(names.empty());
  if (names.empty()) message_->setText(tr("This log has no cameras"));
}

void CameraPanel::show_message(const QString& text) {
  set_cameras({});
  message_->setText(text);
  message_->setVisible(true);
}

QString CameraPanel::message() const { return message_->isVisible() ? message_->text() : QString(); }

void CameraPanel::show_images(const std::vector<CameraImage>& images) {
  for (const CameraImage& image : images) {
    const auto i = static_cast<std::size_t>(image.camera_index);
    if (image.camera_index < 0 || i >= thumbs_.size()) continue;
    QImage q = to_qimage(image.bgr);
    if (q.isNull()) continue;
    images_[i] = q;
    thumbs_[i]->setPixmap(QPixmap::fromImage(q.scaled(thumbs_[i]->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation)));
  }
}

QWidget* CameraPanel::thumbnail(std::size_t camera) const { return camera < thumbs_.size() ? thumbs_[camera] : nullptr; }

QImage CameraPanel::image(std::size_t camera) const { return camera < images_.size() ? images_[camera] : QImage(); }

bool CameraPanel::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::MouseButtonRelease) {
    for (std::size_t i = 0; i < thumbs_.size(); ++i) {
      if (watched == thumbs_[i]) {
        enlarge(i);
        return true;
      }
    }
  }
  return QWidget::eventFilter(watched, event);
}

void CameraPanel::enlarge(std::size_t camera) {
  if (images_[camera].isNull()) return;
  auto* dialog = new QDialog(this);
  dialog->setAttribute(Qt::WA_DeleteOnClose);
  dialog->setWindowTitle(names_[camera]);
  auto* layout = new QVBoxLayout(dialog);
  auto* label = new QLabel(dialog);
  label->setObjectName(QStringLiteral("enlarged"));
  label->setPixmap(QPixmap::fromImage(images_[camera]));
  layout->addWidget(label);
  dialog->show();
}

}  // namespace terrascope::ui
