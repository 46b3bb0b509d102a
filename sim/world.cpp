#include "sim/world.hpp"

#include "core/base/process_memory.hpp"

#include <embree3/rtcore.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/base/error.hpp"

namespace terrascope::sim {
namespace {

constexpr double kTerrainStep_m = 1.0;
const Eigen::Vector3d kSunDir = Eigen::Vector3d(0.35, -0.45, 0.82).normalized();

// Triangles of one Embree geometry, with a material and variant per triangle.
struct MeshBuilder {
  std::vector<float> vertices;  // x, y, z
  std::vector<std::uint32_t> indices;
  std::vector<Material> materials;
  std::vector<std::uint32_t> variants;

  std::uint32_t vertex(const Eigen::Vector3d& p) {
    vertices.insert(vertices.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
    return static_cast<std::uint32_t>(vertices.size() / 3 - 1);
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, Material m, std::uint32_t variant) {
    indices.insert(indices.end(), {a, b, c});
    materials.push_back(m);
    variants.push_back(variant);
  }
  void quad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d,
            Material m, std::uint32_t variant) {
    const std::uint32_t i = vertex(a), j = vertex(b), k = vertex(c), l = vertex(d);
    triangle(i, j, k, m, variant);
    triangle(i, k, l, m, variant);
  }
  void box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Material m, std::uint32_t variant) {
    const auto p = [&](int x, int y, int z) {
      return Eigen::Vector3d(x ? hi.x() : lo.x(), y ? hi.y() : lo.y(), z ? hi.z() : lo.z());
    };
    quad(p(0, 0, 0), p(0, 1, 0), p(1, 1, 0), p(1, 0, 0), m, variant);  // bottom
    quad(p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1), m, variant);  // top
    quad(p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1), m, variant);  // −y
    quad(p(0, 1, 0), p(0, 1, 1), p(1, 1, 1), p(1, 1, 0), m, variant);  // +y
    quad(p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0), m, variant);  // −x
    quad(p(1, 0, 0), p(1, 1, 0), p(1, 1, 1), p(1, 0, 1), m, variant);  // +x
  }
  // A vertical prism with `sides` faces (trunks, poles), capped on top.
  void prism(const Eigen::Vector2d& c, double r, double z0, double z1, int sides, Material m) {
    for (int i = 0; i < sides; ++i) {
      const double a0 = 2 * std::numbers::pi * i / sides;
      const double a1 = 2 * std::numbers::pi * (i + 1) / sides;
      const Eigen::Vector3d p0(c.x() + r * std::cos(a0), c.y() + r * std::sin(a0), z0);
      const Eigen::Vector3d p1(c.x() + r * std::cos(a1), c.y() + r * std::sin(a1), z0);
      quad(p0, p1, {p1.x(), p1.y(), z1}, {p0.x(), p0.y(), z1}, m, 0);
      const std::uint32_t top = vertex({c.x(), c.y(), z1});
      triangle(vertex({p0.x(), p0.y(), z1}), vertex({p1.x(), p1.y(), z1}), top, m, 0);
    }
  }
  // A lumpy sphere (tree canopy): a subdivided octahedron with a deterministic radius wobble.
  void canopy(const Eigen::Vector3d& c, double r, std::uint32_t seed) {
    std::vector<std::array<Eigen::Vector3d, 3>> tris = {
        {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},  {{{0, 1, 0}, {-1, 0, 0}, {0, 0, 1}}},
        {{{-1, 0, 0}, {0, -1, 0}, {0, 0, 1}}}, {{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}},
        {{{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}},  {{{-1, 0, 0}, {0, 1, 0}, {0, 0, -1}}},
        {{{0, -1, 0}, {-1, 0, 0}, {0, 0, -1}}}, {{{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}}};
    for (int level = 0; level < 3; ++level) {
      std::vector<std::array<Eigen::Vector3d, 3>> next;
      for (const auto& t : tris) {
        const Eigen::Vector3d a = (t[0] + t[1]).normalized(), b = (t[1] + t[2]).normalized(),
                              d = (t[2] + t[0]).normalized();
        next.push_back({t[0], a, d});
        next.push_back({a, t[1], b});
        next.push_back({d, b, t[2]});
        next.push_back({a, b, d});
      }
      tris = std::move(next);
    }
    const auto place = [&](const Eigen::Vector3d& u) {
      const double wobble = 0.85 + 0.3 * value_noise(u.x() * 2 + u.z(), u.y() * 2 - u.z(), seed);
      return vertex(c + Eigen::Vector3d(u.x(), u.y(), 0.8 * u.z()) * r * wobble);
    };
    for (const auto& t : tris) triangle(place(t[0]), place(t[1]), place(t[2]), Material::kFoliage, 0);
  }
};

void add_building(MeshBuilder& m, const Building& b) {
  const double slab = 0.3;
  m.box({b.min_m.x(), b.min_m.y(), b.base_z_m}, {b.max_m.x(), b.max_m.y(), b.top_z_m - slab}, Material::kWall,
        b.variant);
  const double o = b.overhang_m;
  m.box({b.min_m.x() - o, b.min_m.y() - o, b.top_z_m - slab}, {b.max_m.x() + o, b.max_m.y() + o, b.top_z_m},
        Material::kRoof, b.variant);
}

void add_car(MeshBuilder& m, const Car& c) {
  const double half_l = 2.2, half_w = 0.9;
  const Eigen::Vector2d h = c.along_x ? Eigen::Vector2d(half_l, half_w) : Eigen::Vector2d(half_w, half_l);
  const double z = c.base_z_m;
  m.box({c.xy_m.x() - h.x(), c.xy_m.y() - h.y(), z + 0.15}, {c.xy_m.x() + h.x(), c.xy_m.y() + h.y(), z + 1.0},
        Material::kCarBody, c.variant);
  const Eigen::Vector2d g = h.cwiseProduct(c.along_x ? Eigen::Vector2d(0.55, 0.92) : Eigen::Vector2d(0.92, 0.55));
  m.box({c.xy_m.x() - g.x(), c.xy_m.y() - g.y(), z + 1.0}, {c.xy_m.x() + g.x(), c.xy_m.y() + g.y(), z + 1.5},
        Material::kCarGlass, c.variant);
}

void add_pole(MeshBuilder& m, const Pole& p) {
  m.prism(p.xy_m, 0.1, p.base_z_m, p.base_z_m + p.height_m, 8, Material::kPoleMetal);
  if (p.sign) {
    m.box({p.xy_m.x() - 0.35, p.xy_m.y() - 0.35, p.base_z_m + 2.4}, {p.xy_m.x() + 0.35, p.xy_m.y() + 0.35, p.base_z_m + 3.1},
          Material::kSignPlate, 0);
  }
}

void add_terrain(MeshBuilder& m, const WorldConfig& c) {
  const int n = static_cast<int>(std::ceil(2 * c.half_size_m / kTerrainStep_m)) + 1;
  const auto base = static_cast<std::uint32_t>(m.vertices.size() / 3);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = -c.half_size_m + i * kTerrainStep_m;
      const double y = -c.half_size_m + j * kTerrainStep_m;
      m.vertex({x, y, terrain_height_m(c, x, y)});
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const auto v = base + static_cast<std::uint32_t>(j * n + i);
      const auto nn = static_cast<std::uint32_t>(n);
      // The ground's material comes from ground_material() at the hit, not from the triangle.
      m.triangle(v, v + 1, v + nn + 1, Material::kCount, 0);
      m.triangle(v, v + nn + 1, v + nn, Material::kCount, 0);
    }
  }
}

}  // namespace

struct World::Scene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::array<MeshBuilder, 2> meshes;  // 0: terrain, 1: objects

  ~Scene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

World::World(const WorldConfig& config) : layout_(make_layout(config)), scene_(std::make_unique<Scene>()) {
  MeshBuilder& terrain = scene_->meshes[0];
  MeshBuilder& objects = scene_->meshes[1];
  add_terrain(terrain, config);
  for (const Building& b : layout_.buildings) add_building(objects, b);
  for (const Tree& t : layout_.trees) {
    objects.prism(t.xy_m, 0.18, t.base_z_m, t.base_z_m + t.trunk_height_m + t.canopy_radius_m * 0.5, 7,
                  Material::kBark);
    objects.canopy({t.xy_m.x(), t.xy_m.y(), t.base_z_m + t.trunk_height_m + t.canopy_radius_m * 0.6},
                   t.canopy_radius_m, static_cast<std::uint32_t>(t.xy_m.x() * 31 + t.xy_m.y() * 17));
  }
  for (const Car& c : layout_.cars) add_car(objects, c);
  for (const Pole& p : layout_.poles) add_pole(objects, p);

  scene_->device = rtcNewDevice("threads=1");
  if (!scene_->device) throw Error("embree: cannot create a device");
  rtcSetDeviceMemoryMonitorFunction(scene_->device, &count_embree_memory, nullptr);
  scene_->scene = rtcNewScene(scene_->device);
  rtcSetSceneBuildQuality(scene_->scene, RTC_BUILD_QUALITY_HIGH);
  // Robust traversal: rays grazing a mesh edge (a laser along a terrain grid line) must not
  // slip through the crack.
  rtcSetSceneFlags(scene_->scene, RTC_SCENE_FLAG_ROBUST);
  for (std::size_t id = 0; id < scene_->meshes.size(); ++id) {
    const MeshBuilder& m = scene_->meshes[id];
    if (m.indices.empty()) continue;
    RTCGeometry g = rtcNewGeometry(scene_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), m.vertices.size() / 3));
    std::copy(m.vertices.begin(), m.vertices.end(), v);
    auto* ix = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(std::uint32_t), m.indices.size() / 3));
    std::copy(m.indices.begin(), m.indices.end(), ix);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(scene_->scene, g, static_cast<unsigned>(id));
    rtcReleaseGeometry(g);
    triangles_ += m.indices.size() / 3;
  }
  rtcCommitScene(scene_->scene);
  if (rtcGetDeviceError(scene_->device) != RTC_ERROR_NONE) throw Error("embree: scene build failed");
}

World::~World() = default;

std::optional<WorldHit> World::cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                    double t_max) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = static_cast<float>(o.x());
  rh.ray.org_y = static_cast<float>(o.y());
  rh.ray.org_z = static_cast<float>(o.z());
  rh.ray.dir_x = static_cast<float>(d.x());
  rh.ray.dir_y = static_cast<float>(d.y());
  rh.ray.dir_z = static_cast<float>(d.z());
  rh.ray.tnear = static_cast<float>(t_min);
  rh.ray.tfar = static_cast<float>(t_max);
  rh.ray.mask = 0xFFFFFFFFU;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;

  WorldHit hit;
  hit.range_m = static_cast<double>(rh.ray.tfar);
  hit.point_m = o + hit.range_m * d;
  Eigen::Vector3d n = Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).cast<double>();
  n.normalize();
  if (n.dot(d) > 0) n = -n;
  hit.normal = n;
  const MeshBuilder& m = scene_->meshes[rh.hit.geomID];
  hit.material = m.materials[rh.hit.primID];
  hit.variant = m.variants[rh.hit.primID];
  if (hit.material == Material::kCount) {
    // The ground: its material, and the analytic normal the mesh samples, come from (x, y).
    hit.material = ground_material(layout_, hit.point_m.x(), hit.point_m.y());
    hit.normal = terrain_normal(config(), hit.point_m.x(), hit.point_m.y());
  }
  if (hit.material == Material::kWall && std::abs(n.z()) < 0.5) {
    // Windows: 1.2 m × 1.4 m on a 3 m grid along the wall and per 3 m storey.
    const double along = std::abs(n.x()) > std::abs(n.y()) ? hit.point_m.y() : hit.point_m.x();
    const double u = along / 3.0 - std::floor(along / 3.0);
    const double v = hit.point_m.z() / 3.0 - std::floor(hit.point_m.z() / 3.0);
    if (u > 0.3 && u < 0.7 && v > 0.35 && v < 0.82) hit.material = Material::kWindow;
  }
  return hit;
}

Eigen::Vector3f World::shaded_color(const WorldHit& hit) const {
  // Lambert sun plus sky light: view-independent, so a point has one true colour.
  const double sun = std::max(0.0, hit.normal.dot(kSunDir));
  const double light = 0.45 + 0.65 * sun;
  // Ground patterns are functions of (x, y) alone, so the ground has one true colour per (x, y).
  const Eigen::Vector3d p = is_ground(hit.material) ? Eigen::Vector3d(hit.point_m.x(), hit.point_m.y(), 0.0) : hit.point_m;
  const Eigen::Vector3f c = albedo(hit.material, p, hit.normal, hit.variant) * static_cast<float>(light);
  return c.cwiseMin(1.0F);
}

Eigen::Vector3f World::ground_color(double x, double y) const {
  WorldHit h;
  h.point_m = {x, y, 0.0};
  h.normal = terrain_normal(config(), x, y);
  h.material = ground_material(layout_, x, y);
  return shaded_color(h);
}

}  // namespace terrascope::sim
