#pragma once
// The grid a map file was made with (core/geometry/grid.hpp), kept in its meta table as
// voxel_size_m and cell_size_m: a map continues, shows and exports only with its own grid.

#include <optional>

#include "core/geometry/grid.hpp"
#include "core/store/map_store.hpp"
#include "core/terrain/ground_mesh.hpp"

namespace terrascope {

// Nothing for a map that has none yet; StoreError when what it holds is no grid (not a
// number, not positive, the two sizes disagree).
std::optional<GridConfig> stored_grid(const MapStore& store);
void store_grid(MapStore& store, const GridConfig& grid);  // a kWrite store
// The MDB configuration that rebuilds the map's meshes: the defaults on the map's own grid.
GroundMeshConfig stored_mesh_config(const MapStore& store);

}  // namespace terrascope
