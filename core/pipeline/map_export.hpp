#pragma once
// The terrain of a map file at one moment, written as the terrain exports
// (core/export/terrain_exports.hpp): the one way `build --map`, `export` and the application's
// Export take a map to files. The map's own grid (core/store/map_grid.hpp) sizes the mesh.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "core/store/map_store.hpp"

namespace terrascope {

// Which moment: the end of the map (neither set), a time after its first batch, or the state
// right after one batch (what a viewer showed when that batch came in).
struct MapMoment {
  std::optional<double> seconds_after_start;
  std::optional<std::int64_t> batch;
};

// Whether the exports are textured: when the map has textures of that moment, always (a build
// that painted: its exports say so even where nothing was painted), or never (the color mesh).
enum class MapTextures : std::uint8_t { kWhenStored, kAlways, kNever };

struct MapExportOptions {
  MapTextures textures = MapTextures::kWhenStored;
  std::string top_view_path;             // optional
  std::string color_mesh_top_view_path;  // optional
};

struct MapExportCounts {
  std::size_t voxels = 0;  // all of them, ground ones included
  std::size_t ground_voxels = 0;
  std::size_t nodes = 0;
  std::size_t textures = 0;
};

// StoreError when the map holds no batch, or not the one asked for.
MapExportCounts export_map(const MapStore& store, const MapMoment& at, const std::filesystem::path& out_dir,
                           const MapExportOptions& options = {});

}  // namespace terrascope
