#pragma once
// A VTK render window inside a Qt6 QOpenGLWidget (docs/toolchain.md, "VTK inside a Qt6 window").
// Debian's QVTKOpenGLNativeWidget is built for Qt5, so this drives a
// vtkGenericOpenGLRenderWindow from the widget's own context, the way that widget does:
// VTK renders into its own framebuffer, which paintGL blits into the widget's. Mouse and
// wheel events go to a VTK interactor; the view redraws only when something asks for it.

#include <QOpenGLWidget>

#include <vtkNew.h>
#include <vtkSmartPointer.h>

class vtkGenericOpenGLRenderWindow;
class vtkGenericRenderWindowInteractor;
class vtkRenderer;
class vtkObject;
class QMouseEvent;
class QWheelEvent;

namespace terrascope::ui {

class VtkViewWidget : public QOpenGLWidget {
  Q_OBJECT

 public:
  explicit VtkViewWidget(QWidget* parent = nullptr);
  ~VtkViewWidget() override;

  vtkRenderer* renderer() const;
  vtkGenericRenderWindowInteractor* interactor() const;
  // The default Qt surface format VTK needs (3.2 core, depth, stencil, no MSAA). Call before
  // the QApplication is made.
  static void set_default_surface_format();

  // While capturing, a left click is not an orbit: it is reported as clicked() (in VTK display
  // coordinates: pixels from the bottom-left corner), for the measuring tool.
  void set_click_capture(bool on) { capture_clicks_ = on; }

  double last_render_ms() const { return last_render_ms_; }
  std::size_t frames() const { return frames_; }

 signals:
  void rendered(double ms);  // after each frame, with its render time
  void clicked(int x, int y);

 protected:
  void initializeGL() override;
  void resizeGL(int w, int h) override;
  void paintGL() override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void wheelEvent(QWheelEvent* e) override;

 private:
  void forward_mouse(QMouseEvent* e, unsigned long event);
  static void on_make_current(vtkObject* caller, unsigned long event, void* client, void* call);

  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
  vtkSmartPointer<vtkGenericRenderWindowInteractor> interactor_;
  vtkSmartPointer<vtkRenderer> renderer_;
  bool capture_clicks_ = false;
  double last_render_ms_ = 0.0;
  std::size_t frames_ = 0;
};

}  // namespace terrascope::ui
