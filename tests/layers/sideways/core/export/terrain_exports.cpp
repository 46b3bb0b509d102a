#include "core/terrain/ground_mesh.hpp"
#include "core/store/map_store.hpp"
