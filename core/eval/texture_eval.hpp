#pragma once
// How true the terrain's ground colors are: PSNR of what the texture mesh (TDB) and the color
// mesh (one color per MDB vertex, interpolated across each triangle as a renderer does) show
// at the observed texels, against the true ground color there (the simulator knows it). Both
// are scored on the same texels: observed in the TDB, on the mesh, and with all three of the
// triangle's vertices colored.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"

namespace terrascope {

using GroundTruthColor = std::function<std::array<std::uint8_t, 3>(double x_m, double y_m)>;  // RGB

using GroundTruthCategory = std::function<int(double x_m, double y_m)>;  // e.g. the material, ≥ 0

struct TextureScores {
  std::size_t texels = 0;          // texels scored
  double texture_mse = 0.0;        // per channel, in 8-bit units²
  double color_mesh_mse = 0.0;
  double texture_psnr_db() const;  // 10·log10(255² / MSE)
  double color_mesh_psnr_db() const;
};

// Scores every `stride`-th texel along x and y of every texture (stride 1: all); with
// `category`, also per category (index = category).
TextureScores evaluate_textures(const TextureDatabase& tdb, const GroundMesh& mdb, const GroundTruthColor& truth,
                                int stride = 1, const GroundTruthCategory& category = {},
                                std::vector<TextureScores>* by_category = nullptr);

// The color mesh as a texture: for each texel of node k on the mesh, the triangle's vertex
// colors interpolated at the texel's centre (RGB, X = 255), or 0 where a vertex has no color or
// the texel is off the mesh. For side-by-side pictures and for the score above.
NodeTexture color_mesh_texture(const GroundMesh& mdb, NodeKey k);

}  // namespace terrascope
