#include "ui/vtk_view_widget.hpp"

#include <chrono>

#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLFunctions>
#include <QSurfaceFormat>
#include <QWheelEvent>

#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>

namespace terrascope::ui {

void VtkViewWidget::set_default_surface_format() {
  QSurfaceFormat format;
  format.setRenderableType(QSurfaceFormat::OpenGL);
  format.setVersion(3, 2);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setDepthBufferSize(24);
  format.setStencilBufferSize(8);
  format.setAlphaBufferSize(8);
  format.setSamples(0);  // VTK's own multisampling nearly doubles frame time on llvmpipe
  QSurfaceFormat::setDefaultFormat(format);
}

VtkViewWidget::VtkViewWidget(QWidget* parent) : QOpenGLWidget(parent) {
  setFocusPolicy(Qt::StrongFocus);
  setMouseTracking(false);
  window_ = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  window_->SetReadyForRendering(false);  // nothing renders before initializeGL
  window_->SetMultiSamples(0);
  renderer_ = vtkSmartPointer<vtkRenderer>::New();
  window_->AddRenderer(renderer_);

  vtkNew<vtkCallbackCommand> make_current;
  make_current->SetClientData(this);
  make_current->SetCallback(&VtkViewWidget::on_make_current);
  window_->AddObserver(vtkCommand::WindowMakeCurrentEvent, make_current);
  window_->AddObserver(vtkCommand::WindowIsCurrentEvent, make_current);

  interactor_ = vtkSmartPointer<vtkGenericRenderWindowInteractor>::New();
  interactor_->SetRenderWindow(window_);
  interactor_->EnableRenderOff();  // the interactor asks for a frame; Qt decides when to draw
  vtkNew<vtkInteractorStyleTrackballCamera> style;
  interactor_->SetInteractorStyle(style);
  vtkNew<vtkCallbackCommand> render_request;
  render_request->SetClientData(this);
  render_request->SetCallback([](vtkObject*, unsigned long, void* client, void*) {
    static_cast<VtkViewWidget*>(client)->update();
  });
  interactor_->AddObserver(vtkCommand::RenderEvent, render_request);
}

vtkRenderer* VtkViewWidget::renderer() const { return renderer_; }
vtkGenericRenderWindowInteractor* VtkViewWidget::interactor() const { return interactor_; }

VtkViewWidget::~VtkViewWidget() {
  // Release VTK's GL objects while the widget's context still exists.
  if (context() != nullptr) {
    makeCurrent();
    window_->Finalize();
    doneCurrent();
  }
}

// VTK asks for its context: make the widget's context current on its surface only when it is
// not already. QOpenGLWidget::makeCurrent() would rebind Qt's framebuffer behind VTK's state
// cache and leave the view blank (docs/toolchain.md).
void VtkViewWidget::on_make_current(vtkObject*, unsigned long event, void* client, void* call) {
  auto* self = static_cast<VtkViewWidget*>(client);
  QOpenGLContext* ctx = self->context();
  if (event == vtkCommand::WindowIsCurrentEvent) {
    *static_cast<bool*>(call) = ctx != nullptr && QOpenGLContext::currentContext() == ctx;
    return;
  }
  if (ctx != nullptr && QOpenGLContext::currentContext() != ctx) ctx->makeCurrent(ctx->surface());
}

void VtkViewWidget::initializeGL() {
  window_->SetOwnContext(0);
  window_->SetFrameBlitModeToNoBlit();
  window_->SetReadyForRendering(true);
  window_->OpenGLInitContext();
  const qreal dpr = devicePixelRatioF();
  window_->SetSize(static_cast<int>(width() * dpr), static_cast<int>(height() * dpr));
  interactor_->Initialize();  // enables it: the style handles events from now on
}

void VtkViewWidget::resizeGL(int w, int h) {
  const qreal dpr = devicePixelRatioF();
  const int pw = static_cast<int>(w * dpr), ph = static_cast<int>(h * dpr);
  window_->SetSize(pw, ph);
  interactor_->SetSize(pw, ph);
  interactor_->UpdateSize(pw, ph);
}

void VtkViewWidget::paintGL() {
  const auto t0 = std::chrono::steady_clock::now();
  window_->GetState()->Reset();  // Qt touched the GL state since VTK last drew
  window_->Render();
  QOpenGLFunctions* gl = context()->functions();
  gl->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, defaultFramebufferObject());
  window_->GetState()->ResetFramebufferBindings();
  const int* size = window_->GetSize();
  window_->BlitDisplayFramebuffer(0, 0, 0, size[0], size[1], 0, 0, size[0], size[1], GL_COLOR_BUFFER_BIT, GL_NEAREST);
  // Qt composes the widget with its alpha: make it opaque.
  gl->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  gl->glClearColor(0.0F, 0.0F, 0.0F, 1.0F);
  gl->glClear(GL_COLOR_BUFFER_BIT);
  gl->glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  last_render_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++frames_;
  emit rendered(last_render_ms_);
}

void VtkViewWidget::forward_mouse(QMouseEvent* e, unsigned long event) {
  const qreal dpr = devicePixelRatioF();
  const QPointF p = e->position() * dpr;
  const bool ctrl = (e->modifiers() & Qt::ControlModifier) != 0;
  const bool shift = (e->modifiers() & Qt::ShiftModifier) != 0;
  const bool repeat = event != vtkCommand::MouseMoveEvent && e->type() == QEvent::MouseButtonDblClick;
  interactor_->SetEventInformationFlipY(static_cast<int>(p.x()), static_cast<int>(p.y()), ctrl ? 1 : 0, shift ? 1 : 0,
                                        0, repeat ? 1 : 0);
  interactor_->InvokeEvent(event, e);
}

void VtkViewWidget::mousePressEvent(QMouseEvent* e) {
  if (capture_clicks_ && e->button() == Qt::LeftButton) {
    const qreal dpr = devicePixelRatioF();
    emit clicked(static_cast<int>(e->position().x() * dpr), static_cast<int>((height() - e->position().y()) * dpr));
    return;
  }
  switch (e->button()) {
    case Qt::LeftButton: forward_mouse(e, vtkCommand::LeftButtonPressEvent); break;
    case Qt::MiddleButton: forward_mouse(e, vtkCommand::MiddleButtonPressEvent); break;
    case Qt::RightButton: forward_mouse(e, vtkCommand::RightButtonPressEvent); break;
    default: break;
  }
}

void VtkViewWidget::mouseReleaseEvent(QMouseEvent* e) {
  switch (e->button()) {
    case Qt::LeftButton: forward_mouse(e, vtkCommand::LeftButtonReleaseEvent); break;
    case Qt::MiddleButton: forward_mouse(e, vtkCommand::MiddleButtonReleaseEvent); break;
    case Qt::RightButton: forward_mouse(e, vtkCommand::RightButtonReleaseEvent); break;
    default: break;
  }
}

void VtkViewWidget::mouseMoveEvent(QMouseEvent* e) { forward_mouse(e, vtkCommand::MouseMoveEvent); }

void VtkViewWidget::wheelEvent(QWheelEvent* e) {
  const qreal dpr = devicePixelRatioF();
  const QPointF p = e->position() * dpr;
  interactor_->SetEventInformationFlipY(static_cast<int>(p.x()), static_cast<int>(p.y()),
                                        (e->modifiers() & Qt::ControlModifier) ? 1 : 0,
                                        (e->modifiers() & Qt::ShiftModifier) ? 1 : 0);
  const int delta = e->angleDelta().y();
  if (delta > 0) interactor_->InvokeEvent(vtkCommand::MouseWheelForwardEvent, e);
  if (delta < 0) interactor_->InvokeEvent(vtkCommand::MouseWheelBackwardEvent, e);
}

}  // namespace terrascope::ui
