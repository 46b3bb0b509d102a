#include "core/store/map_store.hpp"
#include "core/link/robot_link.hpp"
#include "core/base/error.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
