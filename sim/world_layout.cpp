#include "sim/world_layout.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace terrascope::sim {
namespace {

constexpr double kTau = 2.0 * std::numbers::pi;

// Three rolling components; Σ A·k = 0.249 bounds the slope at atan(0.249) ≈ 14°.
struct Wave {
  double amplitude_m, wavelength_m, direction_rad, phase_rad;
};
constexpr std::array<Wave, 3> kWaves = {{{2.0, 120.0, 0.3, 0.0}, {1.0, 70.0, 1.9, 1.3}, {0.3, 35.0, 4.1, 2.2}}};

// splitmix64: portable, so the same seed gives the same world on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  std::uint32_t variant() { return static_cast<std::uint32_t>(next() >> 40); }

 private:
  std::uint64_t state_;
};

struct Interval {
  double lo, hi;
};

// The intervals between road centrelines (and the world edge), shrunk by `margin`.
std::vector<Interval> blocks_along(const WorldLayout& w, double margin) {
  std::vector<double> edges = {-w.config.half_size_m};
  edges.insert(edges.end(), w.road_offsets_m.begin(), w.road_offsets_m.end());
  edges.push_back(w.config.half_size_m);
  std::vector<Interval> out;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
    const double lo = edges[i] + (i == 0 ? 0.0 : margin);
    const double hi = edges[i + 1] - (i + 2 == edges.size() ? 0.0 : margin);
    if (hi - lo > 10.0) out.push_back({lo, hi});
  }
  return out;
}

double ground_range(const WorldConfig& c, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, bool highest) {
  double best = highest ? -1e9 : 1e9;
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += std::max(1.0, (hi.x() - lo.x()) / 8)) {
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += std::max(1.0, (hi.y() - lo.y()) / 8)) {
      const double h = terrain_height_m(c, x, y);
      best = highest ? std::max(best, h) : std::min(best, h);
    }
  }
  return best;
}

// The park block (0..100, 0..100) that the route crosses on a gravel track along x = 50.
bool in_park(const Eigen::Vector2d& p) { return p.x() > 0 && p.x() < 100 && p.y() > 0 && p.y() < 100; }
bool on_park_track(double x, double y) { return std::abs(x - 50.0) < 2.5 && y > 0.0 && y < 100.0; }

void place_buildings(WorldLayout& w, Rng& rng, const Interval& bx, const Interval& by) {
  // Buildings line the block's sides, set back from the road, with gaps between them.
  for (int side = 0; side < 4; ++side) {
    const bool along_x = side < 2;
    const Interval& run = along_x ? bx : by;
    for (double s = run.lo + rng.uniform(2, 8); s < run.hi - 12.0;) {
      const double width = rng.uniform(10.0, 20.0);
      const double depth = rng.uniform(9.0, 15.0);
      if (s + width > run.hi) break;
      Eigen::Vector2d lo, hi;
      if (along_x) {
        const double y0 = side == 0 ? by.lo + 2.0 : by.hi - 2.0 - depth;
        lo = {s, y0};
        hi = {s + width, y0 + depth};
      } else {
        const double x0 = side == 2 ? bx.lo + 2.0 : bx.hi - 2.0 - depth;
        lo = {x0, s};
        hi = {x0 + depth, s + width};
      }
      const bool overlaps = std::any_of(w.buildings.begin(), w.buildings.end(), [&](const Building& b) {
        return lo.x() < b.max_m.x() + 3 && hi.x() > b.min_m.x() - 3 && lo.y() < b.max_m.y() + 3 &&
               hi.y() > b.min_m.y() - 3;
      });
      if (!overlaps) {
        Building b;
        b.min_m = lo;
        b.max_m = hi;
        b.base_z_m = ground_range(w.config, lo, hi, false) - 0.5;
        b.height_m = rng.uniform(4.5, 12.0);
        b.top_z_m = ground_range(w.config, lo, hi, true) + b.height_m;
        b.overhang_m = rng.chance(0.6) ? rng.uniform(0.6, 1.2) : 0.0;
        b.variant = rng.variant();
        w.buildings.push_back(b);
      }
      s += width + rng.uniform(4.0, 9.0);
    }
  }
}

void place_trees(WorldLayout& w, Rng& rng, const Interval& bx, const Interval& by, int count) {
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d p(rng.uniform(bx.lo + 3, bx.hi - 3), rng.uniform(by.lo + 3, by.hi - 3));
    if (on_park_track(p.x(), p.y()) || std::abs(p.x() - 50.0) < 7.0) continue;
    const bool near_building = std::any_of(w.buildings.begin(), w.buildings.end(), [&](const Building& b) {
      return p.x() > b.min_m.x() - 5 && p.x() < b.max_m.x() + 5 && p.y() > b.min_m.y() - 5 && p.y() < b.max_m.y() + 5;
    });
    if (near_building) continue;
    Tree t;
    t.xy_m = p;
    t.base_z_m = terrain_height_m(w.config, p.x(), p.y()) - 0.3;
    t.trunk_height_m = rng.uniform(2.5, 4.5);
    t.canopy_radius_m = rng.uniform(1.8, 3.5);
    w.trees.push_back(t);
  }
}

void place_street_furniture(WorldLayout& w, Rng& rng) {
  const double h = w.config.half_size_m;
  for (const double o : w.road_offsets_m) {
    for (int along_x = 0; along_x < 2; ++along_x) {
      for (double s = -h + 10; s < h - 10; s += 15.0) {
        const bool near_crossing = std::any_of(w.road_offsets_m.begin(), w.road_offsets_m.end(),
                                               [&](double c) { return std::abs(s - c) < 14.0; });
        if (near_crossing) continue;
        const double side = rng.chance(0.5) ? 1.0 : -1.0;
        auto at = [&](double offset) {
          return along_x ? Eigen::Vector2d(s, o + side * offset) : Eigen::Vector2d(o + side * offset, s);
        };
        if (rng.chance(0.3)) {
          const Eigen::Vector2d p = at(w.config.road_half_width_m + 1.3);
          w.cars.push_back({p, along_x == 1, terrain_height_m(w.config, p.x(), p.y()) - 0.2, rng.variant()});
        }
        if (static_cast<int>((s + h) / 15.0) % 2 == 0) {
          const Eigen::Vector2d p = at(w.config.road_half_width_m + 3.0);
          w.poles.push_back({p, terrain_height_m(w.config, p.x(), p.y()) - 0.3, 6.0, rng.chance(0.4)});
        }
      }
    }
  }
}

}  // namespace

double terrain_height_m(const WorldConfig& c, double x, double y) {
  double z = 0.0;
  for (const Wave& w : kWaves) {
    const double k = kTau / w.wavelength_m;
    z += w.amplitude_m * std::sin(k * (std::cos(w.direction_rad) * x + std::sin(w.direction_rad) * y) + w.phase_rad);
  }
  return c.terrain_amplitude * z;
}

Eigen::Vector3d terrain_normal(const WorldConfig& c, double x, double y) {
  double dzdx = 0.0;
  double dzdy = 0.0;
  for (const Wave& w : kWaves) {
    const double k = kTau / w.wavelength_m;
    const double d = w.amplitude_m * k *
                     std::cos(k * (std::cos(w.direction_rad) * x + std::sin(w.direction_rad) * y) + w.phase_rad);
    dzdx += d * std::cos(w.direction_rad);
    dzdy += d * std::sin(w.direction_rad);
  }
  return Eigen::Vector3d(-c.terrain_amplitude * dzdx, -c.terrain_amplitude * dzdy, 1.0).normalized();
}

Material ground_material(const WorldLayout& w, double x, double y) {
  const double hw = w.config.road_half_width_m;
  // Distance to the nearest road along x (|y − o|) and along y (|x − o|).
  double dy = 1e9;
  double dx = 1e9;
  for (const double o : w.road_offsets_m) {
    dy = std::min(dy, std::abs(y - o));
    dx = std::min(dx, std::abs(x - o));
  }
  const bool on_x_road = dy <= hw;
  const bool on_y_road = dx <= hw;
  if (on_x_road || on_y_road) {
    if (on_x_road && on_y_road) return Material::kAsphalt;  // no paint inside a crossing
    const double d = on_x_road ? dy : dx;
    const double s = on_x_road ? x : y;
    const bool near_crossing = on_x_road ? dx < hw + 1.0 : dy < hw + 1.0;
    if (near_crossing) return Material::kAsphalt;
    const bool centre_dash = d < 0.075 && std::fmod(std::abs(s), 9.0) < 3.0;
    const bool edge_line = d > hw - 0.35 && d < hw - 0.2;
    return centre_dash || edge_line ? Material::kLaneMarking : Material::kAsphalt;
  }
  if (on_park_track(x, y)) return Material::kGravel;
  return value_noise(x / 25.0, y / 25.0, static_cast<std::uint32_t>(w.config.seed) + 99) > 0.62 ? Material::kGravel
                                                                                             : Material::kGrass;
}

WorldLayout make_layout(const WorldConfig& config) {
  WorldLayout w;
  w.config = config;
  for (double o = -std::floor(config.half_size_m / config.road_spacing_m) * config.road_spacing_m;
       o < config.half_size_m; o += config.road_spacing_m) {
    w.road_offsets_m.push_back(o);
  }
  // Streets, then across the park on its gravel track, then around the western blocks.
  w.route_waypoints = {{0, -100}, {0, 0}, {50, 0}, {50, 100}, {0, 100}, {-100, 100}, {-100, -100}};
  if (!config.objects) return w;

  Rng rng(config.seed);
  const double margin = config.road_half_width_m + 6.0;
  for (const Interval& bx : blocks_along(w, margin)) {
    for (const Interval& by : blocks_along(w, margin)) {
      const Eigen::Vector2d centre((bx.lo + bx.hi) / 2, (by.lo + by.hi) / 2);
      if (in_park(centre)) {
        place_trees(w, rng, bx, by, 45);
      } else if (rng.chance(0.7)) {
        place_buildings(w, rng, bx, by);
        place_trees(w, rng, bx, by, 8);
      } else {
        place_trees(w, rng, bx, by, 25);
      }
    }
  }
  place_street_furniture(w, rng);
  return w;
}

}  // namespace terrascope::sim
