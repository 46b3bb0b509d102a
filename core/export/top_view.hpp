#pragma once
// An orthographic top-down picture of the terrain (ground mesh and nonground voxels) for
// reports and quick looks, north up and east right.

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

struct TopViewOptions {
  double pixels_per_m = 10;
  int max_side_px = 4096;  // the scale drops below pixels_per_m when the picture would be larger
  bool draw_voxels = true;
  const TextureDatabase* textures = nullptr;            // set: the ground shows the node textures
  double cell_size_m = GroundMeshConfig{}.cell_size_m;  // the MDB's cell, to find a point's texel
};

inline constexpr int kTopViewMarginPx = 24;
inline constexpr double kTopViewVoxelSide_m = 0.1;  // the default voxel size
inline constexpr std::array<std::uint8_t, 3> kTopViewBackgroundBgr = {40, 40, 40};

// Renders a BGR 8-bit image covering the bounding box (x, y) of the ground vertices and the
// drawn voxels plus a margin of kTopViewMarginPx on every side. With s the scale (px/m) and
// (x_min, y_max) the box's north-west corner, the world point (x, y) lands at
//   column = margin + (x − x_min)·s,  row = margin + (y_max − y)·s
// in continuous pixel coordinates (pixel (c, r) spans [c, c+1) × [r, r+1)); the image is
// ⌈width_m·s⌉ + 2·margin by ⌈height_m·s⌉ + 2·margin.
//   background    dark grey kTopViewBackgroundBgr
//   ground        triangles filled with the vertex colors interpolated (pixel centres that fall
//                 in a triangle); a vertex no camera saw is magenta (kUnmappedVertexRgb).
//                 With options.textures: such a pixel instead takes the texel (nearest, no
//                 filtering) that holds its centre's world (x, y) (texel_at() in
//                 core/export/texture_image.hpp: node ⌊x/side⌋, side = 128·cell_size_m), magenta
//                 where that texel is unmapped (X = 0) or the node has no texture
//   voxels        nonground only (the ground is the mesh), squares of kTopViewVoxelSide_m (at
//                 least 1 px) centred on the voxel, lowest first so the highest stays on top;
//                 a colored voxel in its color, an uncolored one by height (OpenCV's turbo
//                 colormap over the drawn voxels' z range, blue low, red high)
//   scale bar     white, in the bottom margin from column `margin`, 1, 2 or 5 × 10^k m long
//                 (the longest that is at most a third of the image's content width), labelled
// Throws ConfigError for a non-positive scale or a max_side_px of 2·margin or less, or with
// textures a non-positive cell_size_m.
cv::Mat render_top_view(std::span<const NodeMesh> ground, const std::vector<std::span<const ColoredVoxel>>& voxels,
                        const TopViewOptions& options = {});

// Writes the image as PNG. Throws IoError naming the file when it cannot be written.
void write_top_view_png(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace terrascope
