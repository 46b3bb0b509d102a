#pragma once
// The procedural layout of the simulated world, deterministic from a seed: rolling terrain,
// a road grid with lane markings, grass and gravel, buildings with overhanging roofs, trees
// with canopies over the ground, parked cars, street poles with signs, and a default route
// (a loop through streets and across a park).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sim/materials.hpp"

namespace terrascope::sim {

struct WorldConfig {
  std::uint64_t seed = 1;
  double half_size_m = 160.0;        // the world spans [−h, h]² (320 m × 320 m)
  double terrain_amplitude = 1.0;    // 0: flat; 1: rolling hills with slopes up to ~14°
  double road_spacing_m = 100.0;     // road centrelines at multiples of this
  double road_half_width_m = 3.5;    // two 3.5 m lanes
  bool objects = true;               // buildings, trees, cars, poles
};

struct Building {
  Eigen::Vector2d min_m, max_m;  // footprint
  double base_z_m = 0.0;         // below the lowest ground under the footprint
  double height_m = 0.0;         // above the highest ground under the footprint
  double top_z_m = 0.0;
  double overhang_m = 0.0;       // the roof slab reaches this far past the walls
  std::uint32_t variant = 0;
};

struct Tree {
  Eigen::Vector2d xy_m;
  double base_z_m = 0.0;
  double trunk_height_m = 0.0;
  double canopy_radius_m = 0.0;
};

struct Car {
  Eigen::Vector2d xy_m;
  bool along_x = true;  // parked parallel to the x axis
  double base_z_m = 0.0;
  std::uint32_t variant = 0;
};

struct Pole {
  Eigen::Vector2d xy_m;
  double base_z_m = 0.0;
  double height_m = 6.0;
  bool sign = false;
};

struct WorldLayout {
  WorldConfig config;
  std::vector<double> road_offsets_m;  // roads along x at y = o and along y at x = o
  std::vector<Building> buildings;
  std::vector<Tree> trees;
  std::vector<Car> cars;
  std::vector<Pole> poles;
  std::vector<Eigen::Vector2d> route_waypoints;  // closed loop, corners rounded by the route
};

WorldLayout make_layout(const WorldConfig& config);

// The analytic ground height (the mesh samples it every metre).
double terrain_height_m(const WorldConfig& config, double x_m, double y_m);
Eigen::Vector3d terrain_normal(const WorldConfig& config, double x_m, double y_m);

// What the ground is made of at (x, y): road, lane marking, grass or gravel.
Material ground_material(const WorldLayout& layout, double x_m, double y_m);

}  // namespace terrascope::sim
