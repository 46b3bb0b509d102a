#pragma once
// The colours the terrain exports (PLY, glTF, top view) give to what no camera saw, so that
// every export marks the same things the same way.

#include <array>
#include <cstdint>

#include "core/terrain/voxel_map.hpp"

namespace terrascope {

using Rgb8 = std::array<std::uint8_t, 3>;

// A ground-mesh vertex no camera saw: magenta, like the pink of the paper's uncolored mesh.
inline constexpr Rgb8 kUnmappedVertexRgb = {255, 0, 255};

// A voxel no camera saw (color_quality 0): a neutral grey by class, darker for the ground so
// that the two classes stay apart in a viewer.
inline constexpr Rgb8 kUncoloredGroundRgb = {96, 96, 96};
inline constexpr Rgb8 kUncoloredNongroundRgb = {176, 176, 176};
inline constexpr Rgb8 kUncoloredUnknownRgb = {136, 136, 136};

constexpr Rgb8 uncolored_voxel_rgb(VoxelClass cls) {
  switch (cls) {
    case VoxelClass::kGround:
      return kUncoloredGroundRgb;
    case VoxelClass::kNonground:
      return kUncoloredNongroundRgb;
    case VoxelClass::kUnknown:
      break;
  }
  return kUncoloredUnknownRgb;
}

}  // namespace terrascope
