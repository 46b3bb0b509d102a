#include "core/link/robot_stream.hpp"
#include "sim/world.hpp"
