#include <QWidget>
#include <vtkActor.h>
#include <GL/gl.h>
#include <vector>
