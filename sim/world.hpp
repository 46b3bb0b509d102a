#pragma once
// The simulated world as an Embree scene: the terrain mesh and every object, each triangle
// with its material. Ray casts return the hit, its material, colour and ground-truth label.

#include <cstdint>
#include <memory>
#include <optional>

#include <Eigen/Core>

#include "sim/materials.hpp"
#include "sim/world_layout.hpp"

namespace terrascope::sim {

struct WorldHit {
  double range_m = 0.0;
  Eigen::Vector3d point_m;
  Eigen::Vector3d normal;  // unit, facing the ray
  Material material = Material::kCount;
  std::uint32_t variant = 0;
};

class World {
 public:
  explicit World(const WorldConfig& config = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const WorldLayout& layout() const { return layout_; }
  const WorldConfig& config() const { return layout_.config; }

  // The nearest surface along o + t·dir for t in [t_min, t_max); dir need not be unit.
  std::optional<WorldHit> cast(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& dir, double t_min_m,
                               double t_max_m) const;

  double ground_height_m(double x_m, double y_m) const { return terrain_height_m(config(), x_m, y_m); }
  // The colour a camera sees at a surface point: albedo under the fixed sun and sky light.
  Eigen::Vector3f shaded_color(const WorldHit& hit) const;
  // The true colour of the ground at (x, y), as the cameras see it (objects ignored).
  Eigen::Vector3f ground_color(double x_m, double y_m) const;

  std::size_t triangle_count() const { return triangles_; }

 private:
  struct Scene;
  WorldLayout layout_;
  std::unique_ptr<Scene> scene_;
  std::size_t triangles_ = 0;
};

}  // namespace terrascope::sim
