#include "core/store/map_grid.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "core/base/text_parse.hpp"

namespace terrascope {
namespace {

std::string text(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

std::optional<double> size_m(const MapStore& store, const char* key) {
  const std::optional<std::string> value = store.meta(key);
  if (!value) return std::nullopt;
  // A size is a short number: a long value is no size, and is not parsed at any length.
  const std::optional<std::vector<double>> numbers =
      value->size() <= 32 ? parse_doubles(*value) : std::optional<std::vector<double>>{};
  // A voxel from a millimetre to ten metres: anything else is no map of ours.
  if (!numbers || numbers->size() != 1 || !std::isfinite(numbers->front()) || numbers->front() < 1e-3 ||
      numbers->front() > 10.0) {
    const std::string shown = value->size() <= 32 ? *value : value->substr(0, 32) + "…";
    throw StoreError(store.path().string() + ": its " + key + " '" + shown + "' is not a size in metres");
  }
  return numbers->front();
}

}  // namespace

std::optional<GridConfig> stored_grid(const MapStore& store) {
  const std::optional<double> voxel = size_m(store, "voxel_size_m");
  const std::optional<double> cell = size_m(store, "cell_size_m");
  if (!voxel && !cell) return std::nullopt;
  if (!voxel || !cell || text(*voxel) != text(*cell)) {
    throw StoreError(store.path().string() + ": its voxel and cell sizes disagree (" +
                     (voxel ? text(*voxel) : std::string("none")) + " m, " + (cell ? text(*cell) : std::string("none")) +
                     " m)");
  }
  return GridConfig{.voxel_size_m = *voxel};
}

GroundMeshConfig stored_mesh_config(const MapStore& store) {
  GroundMeshConfig mesh;
  if (const std::optional<GridConfig> grid = stored_grid(store)) mesh.cell_size_m = grid->cell_size_m();
  return mesh;
}

void store_grid(MapStore& store, const GridConfig& grid) {
  store.set_meta("voxel_size_m", text(grid.voxel_size_m));
  store.set_meta("cell_size_m", text(grid.cell_size_m()));
}

}  // namespace terrascope
