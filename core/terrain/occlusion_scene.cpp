#include "core/terrain/occlusion_scene.hpp"

#include "core/base/process_memory.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <embree3/rtcore.h>

#include "core/base/error.hpp"

namespace terrascope {
namespace {

constexpr std::uint64_t kAbsent = std::numeric_limits<std::uint64_t>::max();
constexpr int kGridBorder = 2;  // the coarse mesh's last vertex reaches two cells into the next node
constexpr int kCoarse = 2;      // the occlusion mesh has one vertex per 2 × 2 cells
constexpr int kGridSide = kNodeCells + 2 * kGridBorder;

// One node's occluders: its voxels and its ground mesh, each an Embree scene rebuilt when its
// own revision moves (a vertex color changing does not rebuild the mesh).
struct Layer {
  std::uint64_t revision = kAbsent;
  RTCScene scene = nullptr;  // null when it has no primitives
  unsigned instance = RTC_INVALID_GEOMETRY_ID;  // its instance in the top scene
  std::size_t primitives = 0;
};

// Voxel chunks only grow: their voxels are cut into sealed blocks of kVoxelBlock, built once,
// and a tail rebuilt as it grows. The mesh of a node is rebuilt when its or a neighbour's
// vertex heights changed (the strips and the gap filling reach across). (Per-block mesh scenes
// measured no faster on KITTI: the LiDAR touches most blocks in view every sweep.)
constexpr std::size_t kVoxelBlock = 2048;
constexpr std::uint64_t kMeshStaleChanges = 3000;  // the node's own vertex height changes (~18 % of its cells)
constexpr std::uint64_t kMeshStaleUpdates = 5;

struct Part {
  std::vector<Layer> sealed;  // voxels [i·kVoxelBlock, (i + 1)·kVoxelBlock)
  Layer tail;                 // the rest; revision = the chunk's size when built
  Layer mesh;
  std::uint64_t mesh_built_at = 0;      // the update that built the mesh…
  std::uint64_t mesh_own_revision = 0;  // …and the node's shape revision then
};

void add_spheres(RTCDevice device, RTCScene scene, std::span<const ColoredVoxel> voxels, float radius) {
  if (voxels.empty()) return;
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), voxels.size()));
  for (const ColoredVoxel& voxel : voxels) {
    *v++ = voxel.x_m, *v++ = voxel.y_m, *v++ = voxel.z_m, *v++ = radius;
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
}

// The triangles of one 16 × 16-cell block of a node's mesh (its quads reach the next block's,
// or the +x / +y neighbour node's, first vertices), from the node's height grid.
std::size_t add_mesh_block(RTCDevice device, RTCScene scene, const GroundMesh& mdb, NodeKey key,
                           const std::vector<float>& h, int bx, int by) {
  // The block's mesh at half resolution, each vertex the lowest of its 2 × 2 cells: 4× fewer
  // triangles to build every batch, and a surface that lies on or below the MDB's (a grazing
  // ray must not be stopped by a coarse vertex poking above the real ground).
  const CellKey origin = first_cell(key);
  constexpr int kSide = kBlockCells / kCoarse + 1;  // coarse vertices per block side
  std::array<float, kSide * kSide> z{};
  const int x0 = bx * kBlockCells, y0 = by * kBlockCells;  // node-local cell of the block's first vertex
  auto at = [&](int lx, int ly) {
    return h[static_cast<std::size_t>((ly + kGridBorder) * kGridSide + lx + kGridBorder)];
  };
  for (int j = 0; j < kSide; ++j) {
    for (int i = 0; i < kSide; ++i) {
      float lowest = std::numeric_limits<float>::quiet_NaN();
      for (int dy = 0; dy < kCoarse; ++dy) {
        for (int dx = 0; dx < kCoarse; ++dx) {
          const float v = at(x0 + i * kCoarse + dx, y0 + j * kCoarse + dy);
          if (!std::isnan(v) && !(v >= lowest)) lowest = v;
        }
      }
      z[static_cast<std::size_t>(j * kSide + i)] = lowest;
    }
  }
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Eigen::Vector3f> positions;
  std::array<std::int32_t, kSide * kSide> vertex_of{};
  vertex_of.fill(-1);
  const auto cell = static_cast<float>(mdb.config().cell_size_m);
  auto vertex = [&](int i, int j) {
    auto& id = vertex_of[static_cast<std::size_t>(j * kSide + i)];
    if (id < 0) {
      id = static_cast<std::int32_t>(positions.size());
      // The centre of the 2 × 2 cells: the corner they share.
      const float x = static_cast<float>(origin.x + x0 + i * kCoarse + 1) * cell;
      const float y = static_cast<float>(origin.y + y0 + j * kCoarse + 1) * cell;
      positions.emplace_back(x, y, z[static_cast<std::size_t>(j * kSide + i)]);
    }
    return static_cast<std::uint32_t>(id);
  };
  const auto max_rise = static_cast<float>(kCoarse * mdb.config().max_triangle_rise_m);
  std::array<std::array<int, 3>, 2> tris{};
  auto zc = [&](int i, int j) { return z[static_cast<std::size_t>(j * kSide + i)]; };
  for (int j = 0; j + 1 < kSide; ++j) {
    for (int i = 0; i + 1 < kSide; ++i) {
      const int n = quad_triangles(zc(i, j), zc(i + 1, j), zc(i, j + 1), zc(i + 1, j + 1), max_rise, tris);
      for (int t = 0; t < n; ++t) {
        std::array<std::uint32_t, 3> tri{};
        for (std::size_t c = 0; c < 3; ++c) {
          const int corner = tris[static_cast<std::size_t>(t)][c];
          tri[c] = vertex(i + (corner & 1), j + (corner >> 1));
        }
        triangles.push_back(tri);
      }
    }
  }
  if (triangles.empty()) return 0;
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), positions.size()));
  for (const Eigen::Vector3f& p : positions) *v++ = p.x(), *v++ = p.y(), *v++ = p.z();
  auto* idx = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                  3 * sizeof(std::uint32_t), triangles.size()));
  for (const auto& t : triangles) *idx++ = t[0], *idx++ = t[1], *idx++ = t[2];
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  return triangles.size();
}

RTCScene new_scene(RTCDevice device) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);  // rebuilt often; rays per build are few
  return scene;
}

// The node's and its neighbours' shapes (its mesh's strips and gap filling reach into them).
std::uint64_t shape_signature(const GroundMesh& mdb, NodeKey key) {
  std::uint64_t signature = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (const GroundNode* n = mdb.find({key.x + dx, key.y + dy})) signature += n->shape_revision;
    }
  }
  return signature;
}

// The committed scene of a node's occlusion mesh, block by block; `triangles` its size.
RTCScene build_mesh(RTCDevice device, const GroundMesh& mdb, NodeKey key, std::size_t& triangles) {
  std::vector<float> heights(static_cast<std::size_t>(kGridSide * kGridSide));
  mdb.height_grid(key, kGridBorder, heights, std::numeric_limits<float>::quiet_NaN());
  RTCScene scene = new_scene(device);
  for (int by = 0; by < kBlocksPerSide; ++by) {
    for (int bx = 0; bx < kBlocksPerSide; ++bx) triangles += add_mesh_block(device, scene, mdb, key, heights, bx, by);
  }
  rtcCommitScene(scene);
  return scene;
}

}  // namespace

struct OcclusionScene::Impl {
  RTCDevice device = nullptr;
  // Two top scenes of instances, kept from update to update (an instance is made when its
  // layer is rebuilt, not every batch): every part's voxel layers and the batch's voxels; every
  // part's mesh blocks. Rays test them with different skips.
  RTCScene voxels_top = nullptr;
  RTCScene mesh_top = nullptr;
  Layer extra;
  std::unordered_map<NodeKey, Part, NodeKeyHash> parts;

  // Replaces the layer's scene by `built` (a committed scene, or null for no primitives).
  void set(Layer& layer, RTCScene top, RTCScene built, std::size_t primitives, std::uint64_t revision) {
    drop(layer, top);
    layer.revision = revision;
    layer.primitives = primitives;
    if (built == nullptr) return;
    if (primitives == 0) {
      rtcReleaseScene(built);
      return;
    }
    layer.scene = built;
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(geometry, built);
    const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};  // column-major 3 × 4
    rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
    rtcCommitGeometry(geometry);
    layer.instance = rtcAttachGeometry(top, geometry);
    rtcReleaseGeometry(geometry);
  }
  void drop(Layer& layer, RTCScene top) {
    if (layer.instance != RTC_INVALID_GEOMETRY_ID) rtcDetachGeometry(top, layer.instance);
    if (layer.scene != nullptr) rtcReleaseScene(layer.scene);
    layer = Layer{};
  }
  void drop(Part& part) {
    for (Layer& layer : part.sealed) drop(layer, voxels_top);
    drop(part.tail, voxels_top);
    drop(part.mesh, mesh_top);
  }

  // The steps of update() for one node.
  Part take(NodeKey key);  // the node's part from the last update, or a new one
  // Seals the voxels' full blocks and rebuilds the tail when it grew; returns whether it built.
  bool update_voxels(Part& part, std::span<const ColoredVoxel> voxels, float radius, OcclusionStats& stats);
  // Rebuilds the node's mesh when it is stale after `updates` updates; returns whether it did.
  bool update_mesh(Part& part, NodeKey key, const GroundMesh& mdb, std::uint64_t updates, OcclusionStats& stats);

  ~Impl() {
    for (auto& [key, part] : parts) drop(part);
    drop(extra, voxels_top);
    if (voxels_top != nullptr) rtcReleaseScene(voxels_top);
    if (mesh_top != nullptr) rtcReleaseScene(mesh_top);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

Part OcclusionScene::Impl::take(NodeKey key) {
  Part part;
  if (auto it = parts.find(key); it != parts.end()) {
    part = std::move(it->second);
    parts.erase(it);
  }
  return part;
}

bool OcclusionScene::Impl::update_voxels(Part& part, std::span<const ColoredVoxel> voxels, float radius,
                                         OcclusionStats& stats) {
  bool rebuilt = false;
  while ((part.sealed.size() + 1) * kVoxelBlock <= voxels.size()) {
    RTCScene scene = new_scene(device);
    add_spheres(device, scene, voxels.subspan(part.sealed.size() * kVoxelBlock, kVoxelBlock), radius);
    rtcCommitScene(scene);
    set(part.sealed.emplace_back(), voxels_top, scene, kVoxelBlock, 0);
    rebuilt = true;
  }
  const std::size_t tail_begin = part.sealed.size() * kVoxelBlock;
  if (part.tail.revision != voxels.size()) {
    RTCScene scene = nullptr;
    if (voxels.size() > tail_begin) {
      scene = new_scene(device);
      add_spheres(device, scene, voxels.subspan(tail_begin), radius);
      rtcCommitScene(scene);
    }
    set(part.tail, voxels_top, scene, voxels.size() - tail_begin, voxels.size());
    rebuilt = true;
  }
  stats.spheres += voxels.size();
  return rebuilt;
}

bool OcclusionScene::Impl::update_mesh(Part& part, NodeKey key, const GroundMesh& mdb, std::uint64_t updates,
                                       OcclusionStats& stats) {
  // Rebuilt once a good part of it changed, or its changes are a few updates old: a mesh
  // missing the last sweeps' vertex updates hides almost exactly what the current one would,
  // and rebuilding every node in view every sweep was most of the stage's time on KITTI.
  const std::uint64_t signature = shape_signature(mdb, key);
  const std::uint64_t own = mdb.find(key)->shape_revision;
  const bool stale = part.mesh.revision == kAbsent || own - part.mesh_own_revision > kMeshStaleChanges ||
                     (signature != part.mesh.revision && updates - part.mesh_built_at >= kMeshStaleUpdates);
  if (stale) {
    part.mesh_own_revision = own;
    part.mesh_built_at = updates;
    std::size_t triangles = 0;
    RTCScene scene = build_mesh(device, mdb, key, triangles);
    set(part.mesh, mesh_top, scene, triangles, signature);
  }
  stats.triangles += part.mesh.primitives;
  return stale;
}

OcclusionScene::OcclusionScene(OcclusionConfig config) : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  if (impl_->device == nullptr) {
    throw Error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  }
  rtcSetDeviceMemoryMonitorFunction(impl_->device, &count_embree_memory, nullptr);
  radius_ = config.voxel_radius_m;
  impl_->voxels_top = new_scene(impl_->device);
  impl_->mesh_top = new_scene(impl_->device);
  rtcCommitScene(impl_->voxels_top);
  rtcCommitScene(impl_->mesh_top);
}

OcclusionScene::~OcclusionScene() = default;

void OcclusionScene::update(std::span<const NodeKey> keys, const VoxelMap& pdb, const GroundMesh& mdb,
                            std::span<const ColoredVoxel> extra) {
  Impl& s = *impl_;
  stats_ = {};
  ++updates_;
  // 1. The parts of the nodes `keys`, kept from the last update (or new) and brought up to
  //    date: voxels first, then the mesh. Parts of other nodes are dropped.
  std::unordered_map<NodeKey, Part, NodeKeyHash> kept;
  for (const NodeKey& key : keys) {
    if (kept.contains(key)) continue;
    Part part = s.take(key);
    const VoxelChunk* chunk = pdb.find(key);
    const bool voxels_rebuilt = chunk != nullptr && s.update_voxels(part, chunk->voxels, radius_, stats_);
    const bool mesh_rebuilt = mdb.find(key) != nullptr && s.update_mesh(part, key, mdb, updates_, stats_);
    stats_.parts_rebuilt += (voxels_rebuilt || mesh_rebuilt) ? 1U : 0U;
    kept.emplace(key, std::move(part));
  }
  for (auto& [key, part] : s.parts) s.drop(part);
  s.parts = std::move(kept);
  stats_.parts = s.parts.size();

  // 2. The batch's voxels, then both top scenes.
  RTCScene batch = nullptr;
  if (!extra.empty()) {
    batch = new_scene(s.device);
    add_spheres(s.device, batch, extra, radius_);
    rtcCommitScene(batch);
    stats_.spheres += extra.size();
  }
  s.set(s.extra, s.voxels_top, batch, extra.size(), 0);
  rtcCommitScene(s.voxels_top);
  rtcCommitScene(s.mesh_top);
}

namespace {

bool segment_clear(RTCScene scene, const Eigen::Vector3f& from, const Eigen::Vector3f& dir, float t0, float t1) {
  if (!(t1 > t0)) return true;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray{};
  ray.org_x = from.x(), ray.org_y = from.y(), ray.org_z = from.z();
  ray.dir_x = dir.x(), ray.dir_y = dir.y(), ray.dir_z = dir.z();
  ray.tnear = t0;
  ray.tfar = t1;
  ray.mask = ~0U;
  rtcOccluded1(scene, &context, &ray);
  return ray.tfar >= 0.0F;  // an occluded ray comes back with tfar = −∞
}

}  // namespace

bool OcclusionScene::clear(const Eigen::Vector3f& from, const Eigen::Vector3f& to, float voxel_skip_m,
                           float mesh_skip_m, float end_skip_m) const {
  const Eigen::Vector3f d = to - from;
  const float length = d.norm();
  if (!(length > 0.0F)) return true;  // (or NaN)
  const Eigen::Vector3f dir = d / length;
  const float end = length - end_skip_m;
  return segment_clear(impl_->voxels_top, from, dir, voxel_skip_m, end) &&
         segment_clear(impl_->mesh_top, from, dir, mesh_skip_m, end);
}

}  // namespace terrascope
