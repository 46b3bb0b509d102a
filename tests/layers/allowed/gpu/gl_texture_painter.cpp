#include <epoxy/gl.h>
#include <EGL/egl.h>
#include "core/terrain/texture_job.hpp"
