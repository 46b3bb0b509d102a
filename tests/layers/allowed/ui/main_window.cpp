#include <QWidget>
#include <vtkActor.h>
#include "sim/sim_robot.hpp"
#include "gpu/texture_backend.hpp"
