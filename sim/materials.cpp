#include "sim/materials.hpp"

#include <array>
#include <cmath>

namespace terrascope::sim {
namespace {

std::uint32_t hash2(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  auto h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ULL ^ static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4FULL ^
           (static_cast<std::uint64_t>(seed) << 32);
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 32;
  return static_cast<std::uint32_t>(h);
}

double lattice(std::int64_t x, std::int64_t y, std::uint32_t seed) { return hash2(x, y, seed) / 4294967295.0; }

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

Eigen::Vector3f rgb(int r, int g, int b) {
  return Eigen::Vector3f(static_cast<float>(r), static_cast<float>(g), static_cast<float>(b)) / 255.0F;
}

Eigen::Vector3f mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, double t) {
  return a + static_cast<float>(t) * (b - a);
}

// Fine grain plus coarse blotches, the look of most natural surfaces.
double grain(const Eigen::Vector3d& p, double fine_m, double coarse_m, std::uint32_t seed) {
  return 0.6 * value_noise(p.x() / fine_m, p.y() / fine_m + p.z() / fine_m, seed) +
         0.4 * value_noise(p.x() / coarse_m, p.y() / coarse_m, seed + 17);
}

// The coordinate along a vertical face: y on faces looking ±x, x on faces looking ±y.
double along_face(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  return std::abs(n.x()) > std::abs(n.y()) ? p.y() : p.x();
}

const std::array<Eigen::Vector3f, 6> kWallTones = {rgb(196, 176, 150), rgb(170, 92, 70), rgb(210, 205, 190),
                                                    rgb(150, 140, 130), rgb(190, 150, 110), rgb(120, 130, 140)};
const std::array<Eigen::Vector3f, 6> kCarPaints = {rgb(180, 20, 25),  rgb(30, 60, 150),   rgb(220, 220, 215),
                                                    rgb(25, 25, 28),   rgb(120, 125, 130), rgb(200, 160, 30)};

}  // namespace

double value_noise(double x, double y, std::uint32_t seed) {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx);
  const auto iy = static_cast<std::int64_t>(fy);
  const double tx = smooth(x - fx);
  const double ty = smooth(y - fy);
  const double a = lattice(ix, iy, seed) + tx * (lattice(ix + 1, iy, seed) - lattice(ix, iy, seed));
  const double b = lattice(ix, iy + 1, seed) + tx * (lattice(ix + 1, iy + 1, seed) - lattice(ix, iy + 1, seed));
  return a + ty * (b - a);
}

std::uint16_t semantic_label(Material m) {
  switch (m) {
    case Material::kAsphalt: return label::kRoad;
    case Material::kLaneMarking: return label::kLaneMarking;
    case Material::kGrass: return label::kTerrain;
    case Material::kGravel: return label::kOtherGround;
    case Material::kWall:
    case Material::kWindow:
    case Material::kRoof: return label::kBuilding;
    case Material::kBark: return label::kTrunk;
    case Material::kFoliage: return label::kVegetation;
    case Material::kCarBody:
    case Material::kCarGlass: return label::kCar;
    case Material::kPoleMetal: return label::kPole;
    case Material::kSignPlate: return label::kTrafficSign;
    case Material::kCount: break;
  }
  return 0;
}

bool is_ground(Material m) {
  return m == Material::kAsphalt || m == Material::kLaneMarking || m == Material::kGrass || m == Material::kGravel;
}

float reflectance(Material m) {
  switch (m) {
    case Material::kAsphalt: return 0.08F;
    case Material::kLaneMarking: return 0.75F;  // retro-reflective paint
    case Material::kGrass: return 0.35F;
    case Material::kGravel: return 0.25F;
    case Material::kWall: return 0.45F;
    case Material::kWindow: return 0.05F;
    case Material::kRoof: return 0.2F;
    case Material::kBark: return 0.3F;
    case Material::kFoliage: return 0.4F;
    case Material::kCarBody: return 0.5F;
    case Material::kCarGlass: return 0.05F;
    case Material::kPoleMetal: return 0.6F;
    case Material::kSignPlate: return 0.95F;  // retro-reflective sheeting
    case Material::kCount: break;
  }
  return 0.0F;
}

Eigen::Vector3f albedo(Material m, const Eigen::Vector3d& p, const Eigen::Vector3d& n, std::uint32_t variant) {
  switch (m) {
    case Material::kAsphalt: return mix(rgb(52, 52, 56), rgb(88, 88, 92), grain(p, 0.05, 3.0, 1));
    case Material::kLaneMarking: return mix(rgb(215, 215, 205), rgb(240, 240, 232), grain(p, 0.05, 1.0, 2));
    case Material::kGrass: {
      const double g = grain(p, 0.08, 6.0, 3);
      return mix(rgb(58, 96, 34), rgb(112, 150, 60), g);
    }
    case Material::kGravel: return mix(rgb(140, 128, 110), rgb(190, 180, 160), value_noise(p.x() / 0.04, p.y() / 0.04, 4));
    case Material::kWall: {
      const Eigen::Vector3f tone = kWallTones[variant % kWallTones.size()];
      // Brick courses: a darker mortar line every 0.25 m.
      const double course = p.z() / 0.25 - std::floor(p.z() / 0.25);
      return course < 0.08 ? tone * 0.75F : tone * static_cast<float>(0.9 + 0.1 * grain(p, 0.1, 2.0, 5));
    }
    case Material::kWindow: {
      const double sky = 0.5 + 0.5 * value_noise(along_face(p, n) / 2.0, p.z() / 2.0, 6);
      return mix(rgb(30, 45, 70), rgb(90, 120, 150), sky);
    }
    case Material::kRoof: {
      const double tile = std::abs(n.x()) > 0.5 ? p.y() : p.x();
      const bool seam = (tile / 0.4 - std::floor(tile / 0.4)) < 0.1;
      const Eigen::Vector3f base = variant % 2 == 0 ? rgb(140, 50, 40) : rgb(70, 72, 78);
      return seam ? base * 0.7F : base;
    }
    case Material::kBark: return mix(rgb(70, 50, 35), rgb(110, 80, 55), grain(p, 0.03, 0.5, 7));
    case Material::kFoliage: return mix(rgb(30, 70, 25), rgb(80, 130, 45), grain(p, 0.15, 1.5, 8));
    case Material::kCarBody: return kCarPaints[variant % kCarPaints.size()];
    case Material::kCarGlass: return rgb(25, 35, 45);
    case Material::kPoleMetal: return rgb(150, 152, 155);
    case Material::kSignPlate: return n.z() > 0.9 ? rgb(150, 152, 155) : rgb(20, 80, 170);
    case Material::kCount: break;
  }
  return {1.0F, 0.0F, 1.0F};
}

}  // namespace terrascope::sim
