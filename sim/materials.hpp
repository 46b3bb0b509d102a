#pragma once
// Surface materials of the simulated world: procedural albedo (what a camera sees under
// white light), LiDAR reflectance, and the SemanticKITTI class of each (ground truth).

#include <cstdint>

#include <Eigen/Core>

namespace terrascope::sim {

enum class Material : std::uint8_t {
  kAsphalt,
  kLaneMarking,
  kGrass,
  kGravel,
  kWall,
  kWindow,
  kRoof,
  kBark,
  kFoliage,
  kCarBody,
  kCarGlass,
  kPoleMetal,
  kSignPlate,
  kCount
};

// SemanticKITTI label ids (low 16 bits of a .label entry).
namespace label {
inline constexpr std::uint16_t kCar = 10;
inline constexpr std::uint16_t kRoad = 40;
inline constexpr std::uint16_t kOtherGround = 49;
inline constexpr std::uint16_t kBuilding = 50;
inline constexpr std::uint16_t kLaneMarking = 60;
inline constexpr std::uint16_t kVegetation = 70;
inline constexpr std::uint16_t kTrunk = 71;
inline constexpr std::uint16_t kTerrain = 72;
inline constexpr std::uint16_t kPole = 80;
inline constexpr std::uint16_t kTrafficSign = 81;
}  // namespace label

std::uint16_t semantic_label(Material m);
bool is_ground(Material m);
// Fraction of laser power returned at normal incidence, in [0, 1].
float reflectance(Material m);

// Albedo in linear RGB [0, 1] at world point p of a surface with normal n. `variant` picks
// per-object colours (a building's wall tone, a car's paint).
Eigen::Vector3f albedo(Material m, const Eigen::Vector3d& p, const Eigen::Vector3d& n, std::uint32_t variant);

// Deterministic value noise in [0, 1] (hash of the lattice, smooth interpolation).
double value_noise(double x, double y, std::uint32_t seed);

}  // namespace terrascope::sim
