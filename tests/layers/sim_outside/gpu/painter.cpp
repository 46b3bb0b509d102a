#include <epoxy/gl.h>
#include "sim/world.hpp"
